// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
//
// ICP micro-benchmarks on the hand-sized surface (3,000 -> 15,000 points). Times include the
// target tree build, as a user pays it once per frame. See benchmarks/README.md.
#include <benchmark/benchmark.h>

#include <numbers>

#include <handpose/registration.hpp>

#include "bench_data.hpp"

namespace {

const bench::IcpData& data() {
  static const bench::IcpData d = bench::hand_icp_data();
  return d;
}

void report_error(benchmark::State& state, const Eigen::Isometry3d& T) {
  const auto e = handpose::test::pose_error(T, data().truth);
  state.counters["rot_err_deg"] = e.rotation_deg;
  state.counters["trans_err_mm"] = e.translation_m * 1e3;
}

// handpose::icp, 30 fixed iterations (tolerance 0), one thread; its scratch kept from call to
// call, as a loop over frames keeps it.
void BM_Icp30(benchmark::State& state) {
  const auto& d = data();
  Eigen::Isometry3d T;
  handpose::IcpScratch scratch;
  for (auto _ : state) {
    const handpose::KdTree tree(d.data);
    const auto r = handpose::icp(d.model, tree, {.max_iterations = 30, .tolerance = 0.0},
                                 Eigen::Isometry3d::Identity(), scratch);
    T = r.T_target_source;
    benchmark::DoNotOptimize(T);
  }
  report_error(state, T);
  state.SetItemsProcessed(state.iterations() * 30 * static_cast<std::int64_t>(d.model.size()));
}
BENCHMARK(BM_Icp30)->Unit(benchmark::kMillisecond);

// handpose::icp with its default stopping rule (at most 30 iterations).
void BM_IcpDefaults(benchmark::State& state) {
  const auto& d = data();
  Eigen::Isometry3d T;
  int iterations = 0;
  handpose::IcpScratch scratch;
  for (auto _ : state) {
    const handpose::KdTree tree(d.data);
    const auto r = handpose::icp(d.model, tree, {}, Eigen::Isometry3d::Identity(), scratch);
    T = r.T_target_source;
    iterations = r.iterations;
  }
  report_error(state, T);
  state.counters["iterations"] = iterations;
}
BENCHMARK(BM_IcpDefaults)->Unit(benchmark::kMillisecond);

// The baseline: a plain nanoflann 1-NN + Kabsch loop, 30 iterations.
void BM_PlainLoop30(benchmark::State& state) {
  const auto& d = data();
  Eigen::Isometry3d T;
  for (auto _ : state) {
    const handpose::KdTree tree(d.data);
    T = bench::plain_icp(d.model, tree, 30);
    benchmark::DoNotOptimize(T);
  }
  report_error(state, T);
}
BENCHMARK(BM_PlainLoop30)->Unit(benchmark::kMillisecond);

// The same loop on nanoflann used directly (no handpose wrapper): the reference of issue #2.
void BM_PlainNanoflann30(benchmark::State& state) {
  const auto& d = data();
  Eigen::Isometry3d T;
  for (auto _ : state) {
    T = bench::plain_nanoflann_icp(d.model, d.data, 30);
    benchmark::DoNotOptimize(T);
  }
  report_error(state, T);
}
BENCHMARK(BM_PlainNanoflann30)->Unit(benchmark::kMillisecond);

// The paper's stochastic ICP, 50 x 10 + 30, with the library's defaults (coarse restarts,
// acceleration), on arg(0) threads; its scratch kept from call to call.
void BM_StochasticIcp(benchmark::State& state) {
  const auto d = bench::stochastic_trial(7, 60.0 * std::numbers::pi / 180);
  Eigen::Isometry3d T;
  handpose::IcpScratch scratch;
  for (auto _ : state) {
    const handpose::KdTree tree(d.data);
    const auto r = handpose::stochastic_icp(
        d.model, tree, {.seed = 1, .num_threads = static_cast<int>(state.range(0))}, scratch);
    T = r.T_target_source;
    benchmark::DoNotOptimize(T);
  }
  const auto e = handpose::test::pose_error_at(T, d.truth, handpose::test::centroid(d.model));
  state.counters["rot_err_deg"] = e.rotation_deg;
  state.counters["trans_err_mm"] = e.translation_m * 1e3;
}
BENCHMARK(BM_StochasticIcp)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same with the paper's exact recipe: every model point in every restart, plain ICP.
void BM_StochasticIcpPaperExact(benchmark::State& state) {
  const auto d = bench::stochastic_trial(7, 60.0 * std::numbers::pi / 180);
  handpose::IcpScratch scratch;
  for (auto _ : state) {
    const handpose::KdTree tree(d.data);
    const auto r = handpose::stochastic_icp(d.model, tree,
                                            {.seed = 1,
                                             .num_threads = static_cast<int>(state.range(0)),
                                             .restart_model_points = 0,
                                             .acceleration = false},
                                            scratch);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_StochasticIcpPaperExact)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The plain loop run as stochastic ICP (50 x 10 + 30 plain iterations, every point).
void BM_StochasticPlainLoop(benchmark::State& state) {
  const auto d = bench::stochastic_trial(7, 60.0 * std::numbers::pi / 180);
  for (auto _ : state) {
    const handpose::KdTree tree(d.data);
    handpose::Rng rng(1);
    Eigen::Isometry3d best;
    double best_rmse = 1e300;
    const Eigen::Vector3d cm = handpose::test::centroid(d.model);
    const Eigen::Vector3d cd = handpose::test::centroid(d.data);
    for (int r = 0; r < 50; ++r) {
      Eigen::Isometry3d T0 = Eigen::Isometry3d::Identity();
      T0.linear() = rng.rotation();
      T0.translation() = cd + handpose::test::gaussian_vector(rng, 0.1) - T0.linear() * cm;
      const Eigen::Isometry3d T = bench::plain_icp(d.model, tree, 10, T0);
      const double e = handpose::rmse(d.model, T, tree);
      if (e < best_rmse) {
        best_rmse = e;
        best = T;
      }
    }
    benchmark::DoNotOptimize(bench::plain_icp(d.model, tree, 30, best));
  }
}
BENCHMARK(BM_StochasticPlainLoop)->Unit(benchmark::kMillisecond)->Iterations(2);

// Closed-form registration of 3,000 pairs, against Eigen::umeyama on the same pairs (which
// needs Eigen matrices: its time includes building them from the user's layout).
void BM_EstimateRigid(benchmark::State& state) {
  const auto& d = data();
  const auto moved = handpose::test::transformed(d.model, d.truth);
  for (auto _ : state)
    benchmark::DoNotOptimize(handpose::estimate_rigid(d.model, moved));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(d.model.size()));
}
BENCHMARK(BM_EstimateRigid)->Unit(benchmark::kMicrosecond);

void BM_EigenUmeyama(benchmark::State& state) {
  const auto& d = data();
  const auto moved = handpose::test::transformed(d.model, d.truth);
  for (auto _ : state) {
    Eigen::Matrix3Xd a(3, static_cast<Eigen::Index>(d.model.size()));
    Eigen::Matrix3Xd b(3, static_cast<Eigen::Index>(d.model.size()));
    for (std::size_t i = 0; i < d.model.size(); ++i) {
      a.col(static_cast<Eigen::Index>(i)) = d.model[i].cast<double>();
      b.col(static_cast<Eigen::Index>(i)) = moved[i].cast<double>();
    }
    benchmark::DoNotOptimize(Eigen::umeyama(a, b, false));
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(d.model.size()));
}
BENCHMARK(BM_EigenUmeyama)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
