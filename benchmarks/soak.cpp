// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
//
// soak: a long run of synthetic VGA frames through HandPoseEstimator (issue #7), cycling the
// five sequences (static, rotate, ball, bottle, gestures; `per-sequence` frames of each, one
// estimator per sequence, reset at the start of each pass as a host would at a new session).
// Reports time per frame over the run (median per tenth of the run), the resident memory
// after the first cycle (warm-up), at the end and at its peak, and checks that the last pass
// of every sequence gives exactly what a fresh estimator gives on the same frames.
//
//   soak [--frames N] [--per-sequence K] [--check] [--json FILE]
//
// --check (CI's 300-frame run) exits 1 when a result differs from the fresh estimator's or the
// memory grows after warm-up by more than 16 MB (or the run is too short to tell); time is
// reported, never judged.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <handpose/matching.hpp>
#include <handpose/synth.hpp>

#include "common/synthetic.hpp"
#include "proc_stats.hpp"

namespace {

namespace hs = handpose::synth;
namespace ex = handpose::examples;

// What must repeat exactly: the state and, per track, the template and its pose and error.
bool same(const handpose::FrameResult& a, const handpose::FrameResult& b) {
  if (a.state != b.state || a.tracks.size() != b.tracks.size() ||
      a.cluster_count != b.cluster_count)
    return false;
  for (std::size_t k = 0; k < a.tracks.size(); ++k) {
    const auto& s = a.tracks[k];
    const auto& t = b.tracks[k];
    if (s.role != t.role || s.template_name != t.template_name || s.rmse != t.rmse ||
        s.T_camera_model.matrix() != t.T_camera_model.matrix())
      return false;
  }
  return true;
}

double median(std::vector<double> v) {
  if (v.empty())
    return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 10000, per_sequence = 60;
  bool check = false;
  std::string json;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--frames" && k + 1 < argc) {
      frames = std::max(1, std::atoi(argv[++k]));
    } else if (a == "--per-sequence" && k + 1 < argc) {
      per_sequence = std::max(1, std::atoi(argv[++k]));
    } else if (a == "--check") {
      check = true;
    } else if (a == "--json" && k + 1 < argc) {
      json = argv[++k];
    } else {
      std::fprintf(stderr, "usage: soak [--frames N] [--per-sequence K] [--check] [--json FILE]\n");
      return 2;
    }
  }
  const auto& names = hs::sequence_names();
  const auto all = hs::make_templates();
  struct Stream {
    std::string name;
    hs::Sequence seq;
    handpose::TemplateSet templates;
    handpose::EstimatorParams params;
    std::unique_ptr<handpose::HandPoseEstimator> est;
    std::size_t length = 0;
    std::vector<handpose::FrameResult> pass, last_complete;  // results of the current pass
  };
  std::vector<Stream> streams;
  for (const auto& n : names) {
    Stream s;
    s.name = n;
    s.seq = hs::make_sequence(n, {.seed = 1});
    s.templates = ex::template_set_for(n, all);
    s.params = ex::estimator_params_for(n, 1, 1);
    s.est = std::make_unique<handpose::HandPoseEstimator>(s.templates, s.params);
    s.length = std::min<std::size_t>(static_cast<std::size_t>(per_sequence), s.seq.size());
    streams.push_back(std::move(s));
  }
  std::size_t cycle = 0;
  for (const auto& s : streams)
    cycle += s.length;

  std::vector<double> ms(static_cast<std::size_t>(frames));
  std::vector<std::pair<int, long>> rss_samples;  // (frames done, VmRSS kB) every 10 frames
  std::size_t stream = 0, index = 0;
  for (int f = 0; f < frames; ++f) {
    Stream& s = streams[stream];
    if (index == 0) {
      s.est->reset();
      s.pass.clear();
    }
    const auto frame = s.seq.render(index);  // untimed
    const double t0 = bench::now_ms();
    const auto& r = s.est->process(frame.points);
    ms[static_cast<std::size_t>(f)] = bench::now_ms() - t0;
    s.pass.push_back(r);
    if (++index == s.length) {
      s.last_complete.swap(s.pass);
      index = 0;
      stream = (stream + 1) % streams.size();
    }
    if ((f + 1) % 10 == 0 || f + 1 == frames)
      rss_samples.emplace_back(f + 1, bench::status_kb("VmRSS"));
  }
  const long rss_end = bench::status_kb("VmRSS");
  const long rss_peak = bench::status_kb("VmHWM");

  // The last complete pass of each sequence against a fresh estimator on the same frames.
  int compared = 0, differing = 0;
  for (auto& s : streams) {
    if (s.last_complete.empty())
      continue;
    handpose::HandPoseEstimator fresh(s.templates, s.params);
    for (std::size_t i = 0; i < s.last_complete.size(); ++i) {
      const auto& r = fresh.process(s.seq.render(i).points);
      ++compared;
      differing += same(r, s.last_complete[i]) ? 0 : 1;
    }
  }

  // Time per frame by tenths of the run.
  std::vector<double> windows;
  const int tenth = std::max(1, frames / 10);
  for (int a = 0; a < frames; a += tenth) {
    const int b = std::min(frames, a + tenth);
    windows.push_back(median(std::vector<double>(ms.begin() + a, ms.begin() + b)));
  }
  // Warm-up is the first cycle (or the first tenth of the run, if longer): workspaces grow
  // to the largest frame they meet. Growth: the highest resident size in the second half of the
  // run over the highest between warm-up and the half.
  const int warm_end = std::max(static_cast<int>(cycle), frames / 10);
  long rss_warm = -1, rss_late = -1;
  for (const auto& [done, kb] : rss_samples) {
    if (done > warm_end && done <= frames / 2)
      rss_warm = std::max(rss_warm, kb);
    else if (done > frames / 2 && done > warm_end)
      rss_late = std::max(rss_late, kb);
  }
  const bool judged = rss_warm >= 0 && rss_late >= 0;
  const double growth_mb = judged ? static_cast<double>(rss_late - rss_warm) / 1024.0 : 0.0;
  std::printf("soak: %d frames (%zu a cycle: %d of each sequence), median %.2f ms a frame\n",
              frames, cycle, per_sequence, median(ms));
  std::printf("  median ms per tenth of the run:");
  for (const double w : windows)
    std::printf(" %.2f", w);
  std::printf(
      "\n  resident memory: highest after warm-up (frame %d) to mid-run %.1f MB, in the "
      "second half %.1f MB, at the end %.1f MB, peak %.1f MB: growth %.1f MB%s\n",
      warm_end, static_cast<double>(rss_warm) / 1024.0, static_cast<double>(rss_late) / 1024.0,
      static_cast<double>(rss_end) / 1024.0, static_cast<double>(rss_peak) / 1024.0, growth_mb,
      judged ? "" : " (too short to judge)");
  std::printf("  last pass of each sequence against a fresh estimator: %d of %d frames differ\n",
              differing, compared);
  if (!json.empty()) {
    std::ofstream out(json);
    out << "{\"frames\": " << frames << ", \"per_sequence\": " << per_sequence
        << ", \"median_ms\": " << median(ms) << ", \"window_median_ms\": [";
    for (std::size_t i = 0; i < windows.size(); ++i)
      out << (i ? ", " : "") << windows[i];
    out << "], \"warmup_frames\": " << warm_end << ", \"rss_warm_mb\": " << rss_warm / 1024.0
        << ", \"rss_late_mb\": " << rss_late / 1024.0 << ", \"growth_mb\": " << growth_mb
        << ", \"rss_end_mb\": " << rss_end / 1024.0 << ", \"rss_peak_mb\": " << rss_peak / 1024.0
        << ", \"rss_samples\": [";
    for (std::size_t i = 0; i < rss_samples.size(); ++i)
      out << (i ? ", " : "") << "[" << rss_samples[i].first << ", "
          << rss_samples[i].second / 1024.0 << "]";
    out << "], \"compared\": " << compared << ", \"differing\": " << differing << "}\n";
  }
  if (check && (differing > 0 || compared == 0 || !judged || growth_mb > 16.0)) {
    std::fprintf(stderr, "soak: FAILED (%d differing frames of %d, %.1f MB growth)\n", differing,
                 compared, growth_mb);
    return 1;
  }
  return 0;
}
