// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
//
// Success rate of stochastic_icp (defaults, seed 1) on the benchmark surface: the target is
// the model turned by a random rotation about its centroid and moved by 5 cm; success is the
// true pose within 2 deg and 5 mm. Prints 100 trials with angles uniform in [0, 90] deg, then
// 20 trials in each 30-degree band up to 180.  Usage: stochastic_success [trials=100]
#include <cstdio>
#include <cstdlib>
#include <numbers>

#include "bench_data.hpp"

namespace {

bool trial_ok(std::uint64_t seed, double angle, int threads) {
  const auto d = bench::stochastic_trial(seed, angle);
  const handpose::KdTree tree(d.data);
  const auto r = handpose::stochastic_icp(d.model, tree, {.seed = 1, .num_threads = threads});
  const auto e =
      handpose::test::pose_error_at(r.T_target_source, d.truth, handpose::test::centroid(d.model));
  return r.ok() && e.rotation_deg < 2.0 && e.translation_m < 0.005;
}

}  // namespace

int main(int argc, char** argv) {
  const int trials = argc > 1 ? std::atoi(argv[1]) : 100;
  const double deg = std::numbers::pi / 180.0;
  int ok = 0;
  for (int i = 0; i < trials; ++i) {
    handpose::Rng rng(500 + static_cast<std::uint64_t>(i));
    const double angle = rng.unit() * 90.0 * deg;
    ok += trial_ok(100 + static_cast<std::uint64_t>(i), angle, 2) ? 1 : 0;
  }
  std::printf("uniform in [0, 90] deg: %d of %d trials recovered (2 deg, 5 mm)\n", ok, trials);
  const int per_band = std::max(1, trials / 5);
  std::printf("| initial angle [deg] | recovered |\n|---|---|\n");
  for (int band = 0; band < 6; ++band) {
    int band_ok = 0;
    for (int i = 0; i < per_band; ++i) {
      handpose::Rng rng(900 + static_cast<std::uint64_t>(band * 1000 + i));
      const double angle = (30.0 * band + 30.0 * rng.unit()) * deg;
      band_ok += trial_ok(2000 + static_cast<std::uint64_t>(band * 1000 + i), angle, 2) ? 1 : 0;
    }
    std::printf("| %d-%d | %d / %d |\n", 30 * band, 30 * band + 30, band_ok, per_band);
  }
  return 0;
}
