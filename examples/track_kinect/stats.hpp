// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// track_kinect's running totals and the summary printed at the end.
#pragma once

#include <algorithm>
#include <cstdio>
#include <map>
#include <string>

#include <handpose/matching.hpp>

#include "common/synthetic.hpp"
#include "track_kinect/sources.hpp"

namespace track_kinect {

/// What the summary reports: the stage timings summed over the frames, the hand templates
/// chosen, and the accuracy where the source has the truth.
struct RunStats {
  long frames = 0;
  double sum_planes = 0, sum_clusters = 0, sum_matching = 0, sum_total = 0;  ///< [ms]
  double first_ms = 0;                                                       ///< [ms]
  std::map<std::string, int> chosen;  ///< frames per chosen hand template
  handpose::examples::Accuracy accuracy;

  /// Counts frame `frames` (its result and input).
  void add(const handpose::FrameResult& r, const Input& in) {
    const auto& tm = r.timings_ms;
    if (frames == 0)
      first_ms = tm.total;
    sum_planes += tm.planes;
    sum_clusters += tm.clusters;
    sum_matching += tm.matching;
    sum_total += tm.total;
    if (in.truth)
      accuracy.add(r, *in.truth);
    if (const handpose::Track* hand = r.track("hand"))
      ++chosen[hand->template_name];
    ++frames;
  }

  /// Frames counted, at least 1 (the divisor of the averages).
  [[nodiscard]] double divisor() const { return static_cast<double>(std::max<long>(frames, 1)); }
  /// Frames per second of processing time.
  [[nodiscard]] double fps() const { return 1000.0 * divisor() / std::max(sum_total, 1e-9); }

  /// Prints the summary of a run on `what` that took wall_s [s] and passed over `skipped` bad
  /// files.
  void print(const std::string& what, long skipped, double wall_s) const {
    namespace ex = handpose::examples;
    const double n = divisor();
    if (frames == 0) {  // no rates to give
      std::printf("\nsummary: %s, 0 frames, %.1f s in all\n", what.c_str(), wall_s);
      if (skipped > 0)
        std::printf("  skipped %ld bad file(s), named above\n", skipped);
      return;
    }
    std::printf("\nsummary: %s, %ld frames, %.1f fps (processing), %.1f s in all\n", what.c_str(),
                frames, fps(), wall_s);
    if (skipped > 0)
      std::printf("  skipped %ld bad file(s), named above\n", skipped);
    std::printf(
        "  time per frame: planes %.2f ms, clusters %.2f ms, matching %.2f ms, total %.2f ms"
        " (first frame %.1f ms)\n",
        sum_planes / n, sum_clusters / n, sum_matching / n, sum_total / n, first_ms);
    if (!chosen.empty()) {
      std::printf("  hand templates chosen:");
      for (const auto& [name, count] : chosen)
        std::printf(" %s %d", name.c_str(), count);
      std::printf("\n");
    }
    if (accuracy.frames == 0)
      return;
    std::printf(
        "  accuracy: best template right in %.1f%% of frames; hand error median %.2f deg"
        " / %.2f mm (95%%: %.2f deg / %.2f mm)\n",
        100.0 * accuracy.gesture_accuracy(), ex::percentile(accuracy.rot_deg, 0.5),
        ex::percentile(accuracy.trans_mm, 0.5), ex::percentile(accuracy.rot_deg, 0.95),
        ex::percentile(accuracy.trans_mm, 0.95));
    if (!accuracy.object_mm.empty()) {
      std::printf(
          "  object %s on the first frame; translation error median %.2f mm; "
          "interaction chosen in %d of %d touching frames\n",
          accuracy.object_identified ? "identified" : "NOT identified",
          ex::percentile(accuracy.object_mm, 0.5), accuracy.interaction_chosen, accuracy.touching);
    }
  }
};

}  // namespace track_kinect
