// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// The examples' clock for HandPoseEstimator's stage timings (EstimatorParams::clock).
#include <chrono>

namespace handpose::examples {

/// [ms] steady_clock, for EstimatorParams::clock
[[nodiscard]] inline double steady_ms() {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace handpose::examples
