// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
//
// kd-tree build and 1-NN queries on 15k points (a hand cluster) and 300k (a VGA frame).
#include <benchmark/benchmark.h>

#include <vector>

#include <handpose/search.hpp>
#include <support/clouds.hpp>

namespace {

std::vector<Eigen::Vector3f> cloud_of(std::size_t n) {
  // Points on a curved surface, as a depth camera sees them, at the benchmark's density scale.
  return handpose::test::hand_surface(3, n, 0.001);
}

void BM_KdTreeBuild(benchmark::State& state) {
  const auto cloud = cloud_of(static_cast<std::size_t>(state.range(0)));
  const Eigen::Vector3f q = cloud[0];
  for (auto _ : state) {
    // The index is built on the first query: construct and query once.
    const handpose::KdTree tree(cloud);
    benchmark::DoNotOptimize(tree.nearest(q));
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_KdTreeBuild)->Arg(15'000)->Arg(300'000)->Unit(benchmark::kMillisecond);

void BM_KdTreeNearest(benchmark::State& state) {
  const auto cloud = cloud_of(static_cast<std::size_t>(state.range(0)));
  const auto queries = handpose::test::hand_surface(4, 4096, 0.002);
  const handpose::KdTree tree(cloud);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(tree.nearest(queries[i++ & 4095]));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_KdTreeNearest)->Arg(15'000)->Arg(300'000);

void BM_BruteForceNearest(benchmark::State& state) {
  const auto cloud = cloud_of(static_cast<std::size_t>(state.range(0)));
  const auto queries = handpose::test::hand_surface(4, 4096, 0.002);
  std::size_t i = 0;
  for (auto _ : state) {
    const Eigen::Vector3f q = queries[i++ & 4095];
    float best = 1e30f;
    for (const auto& p : cloud)
      best = std::min(best, (p - q).squaredNorm());
    benchmark::DoNotOptimize(best);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_BruteForceNearest)->Arg(15'000);

}  // namespace

BENCHMARK_MAIN();
