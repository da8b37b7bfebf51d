// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// Settings shared by the matching tests.

#include <handpose/matching.hpp>

namespace handpose::test {

/// The estimator of the gesture tests: Algorithm 2 (whatever the set holds), seed 3.
[[nodiscard]] inline EstimatorParams gesture_params() {
  EstimatorParams p;
  p.matcher.mode = MatchMode::gestures;
  p.matcher.seed = 3;
  return p;
}

}  // namespace handpose::test
