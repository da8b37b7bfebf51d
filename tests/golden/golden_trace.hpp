// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// The golden trace: HandPoseEstimator over the synthetic sequences, one line per frame, so a
// restructuring that must change no result is checked frame by frame against a recording
// (tests/golden/golden_trace.txt, written by handpose_golden_record).
//
// A line: <sequence> <seed> <frame> <state> <track count>, then per track
// <role> <template> <T_camera_model's top 3 x 4, row by row> <rmse> <score>, then the fitted
// hand (`-` without one): <reported label> <fitted gesture> <handedness> <scale> <energy>
// <wrist, thumb tip and index tip keypoints>.
#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include <handpose/matching.hpp>
#include <handpose/synth.hpp>

#include "common/synthetic.hpp"

namespace handpose::test {

/// The seeds the trace is recorded at.
inline constexpr std::uint64_t golden_seeds[] = {0, 1, 2, 3, 4};

/// Threads of the matcher's searches in the trace (results do not depend on it).
inline constexpr int golden_threads = 2;

/// One frame's line of the trace (see the file's comment).
[[nodiscard]] inline std::string golden_line(const std::string& sequence, std::uint64_t seed,
                                             std::size_t frame, const FrameResult& r) {
  char buf[64];
  std::string line = sequence + " " + std::to_string(seed) + " " + std::to_string(frame) + " " +
                     state_name(r.state) + " " + std::to_string(r.tracks.size());
  const auto number = [&](double v) {
    std::snprintf(buf, sizeof buf, " %.17g", v);
    line += buf;
  };
  for (const auto& t : r.tracks) {
    line += " " + t.role + " " + (t.matched_template.empty() ? "-" : t.matched_template);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 4; ++j)
        number(t.T_camera_model.matrix()(i, j));
    }
    number(t.rmse);
    number(t.score);
    if (!t.hand) {
      line += " -";
      continue;
    }
    const HandFit& f = t.hand->fit;
    line += " " + t.template_name + " " + t.hand->gesture +
            (f.handedness == Handedness::left ? " left" : " right");
    number(f.scale);
    number(f.energy);
    for (const int k : {0, 4, 8})  // the wrist, the thumb's and the index finger's tips
      for (int j = 0; j < 3; ++j)
        number(f.keypoints[static_cast<std::size_t>(k)][j]);
  }
  return line;
}

/// Runs the estimator over the first `frames` frames of `sequence` at `seed` (0 = all), with
/// the templates and parameters examples/evaluate uses, and hands each frame's line to `sink`.
inline void golden_trace(const std::string& sequence, std::uint64_t seed, std::size_t frames,
                         const TemplateSet& all, const std::function<void(std::string)>& sink) {
  const auto seq = synth::make_sequence(sequence, {.seed = seed});
  HandPoseEstimator est(examples::template_set_for(sequence, all),
                        examples::estimator_params_for(sequence, seed, golden_threads));
  const std::size_t n = frames == 0 ? seq.size() : std::min(frames, seq.size());
  for (std::size_t i = 0; i < n; ++i)
    sink(golden_line(sequence, seed, i, est.process(seq.render(i).points)));
}

}  // namespace handpose::test
