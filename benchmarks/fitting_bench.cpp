// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
//
// The articulated fit (issue 22): HandFitter on the hand and arm of the `static` sequence's
// frame 30 (open hand at 1.8 m, full sensor model), one thread. A tracking step from the last
// frame's fit, one Levenberg-Marquardt iteration, and a search from nothing but the cluster's
// shape with the paper's three gestures and with ten. See benchmarks/README.md.
#include <benchmark/benchmark.h>

#include <handpose/fitting.hpp>
#include <handpose/synth.hpp>

namespace {

namespace hs = handpose::synth;

struct Frame {
  hs::DepthFrame frame;
  std::vector<std::uint32_t> hand;  ///< the hand's and the arm's points
};

const Frame& static_frame() {
  static const Frame f = [] {
    const auto seq = hs::make_sequence("static", {.seed = 1});
    Frame out{seq.render(30), {}};
    out.hand = out.frame.indices_of(hs::Label::hand);
    const auto arm = out.frame.indices_of(hs::Label::arm);
    out.hand.insert(out.hand.end(), arm.begin(), arm.end());
    return out;
  }();
  return f;
}

std::vector<handpose::HandPose> poses(std::initializer_list<const char*> names) {
  std::vector<handpose::HandPose> out;
  for (const char* n : names)
    out.push_back(handpose::HandPose::named(n));
  return out;
}

// The argument: HandFitParams::screen_iterations (1, the default; 0: no screen).
void search(benchmark::State& state, const std::vector<handpose::HandPose>& from) {
  const Frame& f = static_frame();
  handpose::HandFitParams p;
  p.screen_iterations = static_cast<int>(state.range(0));
  handpose::HandFitter fitter(handpose::HandModel{}, p);
  handpose::HandFit fit;
  for (auto _ : state) {
    fit = fitter.search(f.frame.points, f.hand, from);
    benchmark::DoNotOptimize(fit.energy);
  }
  state.counters["data_rms_mm"] = fit.residuals.data_rms * 1e3;
  state.counters["scale"] = fit.scale;
}

// A search with the paper's gestures (palm, fist, gun): 12-24 rigid starts, 3 refined.
void BM_HandSearch3(benchmark::State& state) {
  search(state, poses({"palm", "fist", "gun"}));
}
BENCHMARK(BM_HandSearch3)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

// The same with ten named gestures.
void BM_HandSearch10(benchmark::State& state) {
  search(state, poses({"palm", "fist", "gun", "pointing", "victory", "thumbs_up", "ok", "pinch",
                       "count_3", "count_4"}));
}
BENCHMARK(BM_HandSearch10)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

// Tracking: tracking_iterations (8) from the last frame's fit, with the temporal prior.
void BM_HandTrack(benchmark::State& state) {
  const Frame& f = static_frame();
  handpose::HandFitter fitter;
  const handpose::HandFit last = fitter.search(f.frame.points, f.hand, poses({"palm"}));
  handpose::HandFit fit;
  for (auto _ : state) {
    fit = fitter.track(f.frame.points, f.hand, last);
    benchmark::DoNotOptimize(fit.energy);
  }
  state.counters["iterations"] = fitter.params().tracking_iterations;
}
BENCHMARK(BM_HandTrack)->Unit(benchmark::kMicrosecond);

// One iteration (correspondences, normal equations, one step) from the fitted pose.
void BM_HandFitIteration(benchmark::State& state) {
  const Frame& f = static_frame();
  handpose::HandFitParams p;
  p.iterations = 1;
  handpose::HandFitter fitter(handpose::HandModel{}, p);
  const handpose::HandFit last = fitter.search(f.frame.points, f.hand, poses({"palm"}));
  for (auto _ : state) {
    const handpose::HandFit fit = fitter.fit(f.frame.points, f.hand, last.start());
    benchmark::DoNotOptimize(fit.energy);
  }
}
BENCHMARK(BM_HandFitIteration)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
