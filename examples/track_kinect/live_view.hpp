// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// track_kinect's live view in a terminal.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <handpose/matching.hpp>

#include "track_kinect/sources.hpp"

namespace track_kinect {

// The live view: the state, the best template per tracked thing, a bar per candidate's
// probability, the RMSE and the frame rate.
inline std::string live_view(const std::string& what, long frame, long total, double fps,
                             const handpose::FrameResult& r, const Input& in) {
  std::string s;
  char buf[256];
  std::snprintf(buf, sizeof buf, "handpose track_kinect  %s  frame %ld%s  %.1f fps\n", what.c_str(),
                frame, total > 0 ? ("/" + std::to_string(total)).c_str() : "", fps);
  s += buf;
  std::snprintf(
      buf, sizeof buf,
      "state %-11s clusters %zu   planes %.1f  clusters %.1f  matching %.1f  total %.1f ms\n",
      state_name(r.state), r.cluster_count, r.timings_ms.planes, r.timings_ms.clusters,
      r.timings_ms.matching, r.timings_ms.total);
  s += buf;
  if (in.truth) {
    const auto& t = *in.truth;
    s += "truth " + (t.touching ? "hand_" + t.object : t.gesture) +
         (t.object.empty() || t.touching ? "" : " + " + t.object) + "\n";
  }
  if (r.tracks.empty())
    s += "\n  (nothing tracked)\n";
  for (const auto& t : r.tracks) {
    std::snprintf(buf, sizeof buf, "\n%-6s %-14s rmse %5.1f mm  fitness %.2f\n", t.role.c_str(),
                  t.template_name.c_str(), t.rmse * 1e3, t.fitness);
    s += buf;
    if (t.hand) {
      const auto& f = t.hand->fit;
      std::string fingers;
      for (const auto st : t.hand->fingers.fingers)
        fingers += std::string(fingers.empty() ? "" : " ") + handpose::finger_state_name(st);
      std::snprintf(
          buf, sizeof buf, "  fitted %s hand: %s (%s, thumb %s), scale %.2f, fit %.1f mm\n",
          handpose::handedness_name(f.handedness), t.hand->gesture.c_str(), fingers.c_str(),
          handpose::thumb_state_name(t.hand->fingers.thumb), f.scale, f.residuals.data_rms * 1e3);
      s += buf;
    }
    double top = 0.0;
    for (const auto& c : t.candidates)
      top = std::max(top, c.probability);
    for (const auto& c : t.candidates) {
      const int full = 30;
      const int n = top > 0.0 ? static_cast<int>(std::lround(full * c.probability / top)) : 0;
      std::string bar;
      for (int k = 0; k < full; ++k)
        bar += k < n ? "\u2588" : "\u00b7";
      char rmse[16] = "   no fit";  // failed, or not run this frame (templates_by_fit)
      if (std::isfinite(c.rmse))
        std::snprintf(rmse, sizeof rmse, "%5.1f mm", c.rmse * 1e3);
      std::snprintf(buf, sizeof buf, "  %-14s %s %5.3f  %s%s\n", c.template_name.c_str(),
                    bar.c_str(), c.probability, rmse,
                    c.template_name == t.matched_template ? "  <" : "");
      s += buf;
    }
  }
  return s;
}

/// One frame's progress on stdout: the live view on a terminal, else one line.
inline void print_progress(bool tty, const std::string& what, long frame, long total, double fps,
                           const handpose::FrameResult& r, const Input& in) {
  if (tty) {
    std::printf("\x1b[H\x1b[2J%s", live_view(what, frame, total, fps, r, in).c_str());
  } else {
    std::printf("frame %ld %s", frame, handpose::state_name(r.state));
    for (const auto& t : r.tracks)
      std::printf("  %s %s rmse %.1f mm", t.role.c_str(), t.template_name.c_str(), t.rmse * 1e3);
    std::printf("  %.1f ms\n", r.timings_ms.total);
  }
  std::fflush(stdout);
}

}  // namespace track_kinect
