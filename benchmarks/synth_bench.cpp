// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
//
// The virtual Kinect (issue #4): a VGA frame of the hand and forearm in front of a wall, with
// the full sensor model, on one thread; the grasping scene (table, ball); the template set.
// See benchmarks/README.md.
#include <benchmark/benchmark.h>

#include <handpose/synth.hpp>

namespace {

namespace hs = handpose::synth;

// Renders frame `index` of sequence `name` (seed 1) with the full sensor model.
void render_frame(benchmark::State& state, const char* name, std::size_t index) {
  const auto seq = hs::make_sequence(name, {.seed = 1});
  hs::DepthFrame f;
  for (auto _ : state) {
    f = seq.render(index);
    benchmark::DoNotOptimize(f.points.data());
  }
  state.counters["finite"] = static_cast<double>(f.finite_count());
  state.counters["primitives"] = static_cast<double>(seq.frames[index].scene.primitives.size());
}

// Frame 30 of "static" (the open hand at 1.8 m, forearm, wall at 2.0 m).
void BM_RenderHandArmWall(benchmark::State& state) {
  render_frame(state, "static", 30);
}
BENCHMARK(BM_RenderHandArmWall)->Unit(benchmark::kMillisecond);

// The same frame without the sensor model (exact ray casting only).
void BM_RenderHandArmWallIdeal(benchmark::State& state) {
  const auto seq = hs::make_sequence("static", {.seed = 1});
  const hs::DepthCamera cam = seq.camera.ideal();
  hs::DepthFrame f;
  for (auto _ : state) {
    f = cam.render(seq.frames[30].scene, 1);
    benchmark::DoNotOptimize(f.points.data());
  }
}
BENCHMARK(BM_RenderHandArmWallIdeal)->Unit(benchmark::kMillisecond);

// Frame 100 of "ball": the hand holding the ball over a table, wall behind.
void BM_RenderGraspScene(benchmark::State& state) {
  render_frame(state, "ball", 100);
}
BENCHMARK(BM_RenderGraspScene)->Unit(benchmark::kMillisecond);

// Every template (15 gestures, 2 objects, 2 interactions), noise-free.
void BM_MakeTemplates(benchmark::State& state) {
  for (auto _ : state) {
    auto set = hs::make_templates();
    benchmark::DoNotOptimize(set.templates.data());
  }
}
BENCHMARK(BM_MakeTemplates)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
