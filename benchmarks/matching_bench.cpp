// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
//
// The whole frame through HandPoseEstimator::process (issue #5): a VGA Kinect v1 frame of
// the `static` sequence (wall, open hand and forearm at 1.8 m), palm / gun / fist templates,
// or the ten gestures finger states name (the tracking frame's cost should not grow with them),
// or every gesture template (the first frame).
// See benchmarks/README.md.
#include <benchmark/benchmark.h>

#include <vector>

#include <handpose/matching.hpp>
#include <handpose/synth.hpp>

#include "common/clock.hpp"

namespace {

namespace hs = handpose::synth;

struct Data {
  handpose::TemplateSet templates;                   // palm, gun, fist
  handpose::TemplateSet named;                       // every gesture with a finger-state rule
  handpose::TemplateSet gestures;                    // every gesture template (15)
  std::vector<std::vector<Eigen::Vector3f>> frames;  // frames 0..19 of static, seed 1
};

const Data& data() {
  static const Data d = [] {
    Data out;
    const auto all = hs::make_templates();
    for (const char* n : {"palm", "gun", "fist"})
      out.templates.add(all.at(n));
    for (const auto& t : all.templates) {
      if (t.kind != handpose::TemplateKind::gesture)
        continue;
      out.gestures.add(t);
      if (handpose::has_gesture_rule(t.name))
        out.named.add(t);
    }
    const auto seq = hs::make_sequence("static", {.seed = 1});
    for (std::size_t i = 0; i < 20; ++i)
      out.frames.push_back(seq.render(i).points);
    return out;
  }();
  return d;
}

handpose::EstimatorParams params(int threads) {
  handpose::EstimatorParams p;
  p.clock = handpose::examples::steady_ms;  // the stage times it reports
  p.matcher.mode = handpose::MatchMode::gestures;
  p.matcher.num_threads = threads;
  p.matcher.seed = 1;
  return p;
}

// A tracking frame: the estimator has found the hand already (the first frame's search and
// the searches that confirm it on the next FollowParams::confirm_searches frames are done);
// each iteration processes the next frame, cycling, as a live stream does. Arguments: the
// threads; 3 (palm, gun, fist), the 10 named gestures or all 15 (whose label is the
// templates': the approach poses have no finger-state rule); FitStageParams::templates_by_fit.
// With `view`, the camera's image is set (HandPoseEstimator::set_view), as track_kinect sets
// it: the fitted forearm is sampled and tested against the frame's depth.
void tracking_frame(benchmark::State& state, bool view) {
  const auto& d = data();
  auto p = params(static_cast<int>(state.range(0)));
  p.matcher.fit.templates_by_fit = state.range(2) != 0;
  handpose::HandPoseEstimator est(state.range(1) == 3    ? d.templates
                                  : state.range(1) == 10 ? d.named
                                                         : d.gestures,
                                  p);
  if (view) {
    const hs::DepthCamera c;
    est.set_view(handpose::FitView{c.fx, c.fy, c.cx, c.cy, c.width, c.height});
  }
  const auto warm = static_cast<std::size_t>(1 + p.matcher.follow.confirm_searches);
  for (std::size_t k = 0; k < warm; ++k)
    (void)est.process(d.frames[k]);
  std::size_t i = warm;
  handpose::StageTimings sum;
  std::int64_t n = 0;
  for (auto _ : state) {
    const auto& r = est.process(d.frames[i]);
    benchmark::DoNotOptimize(r.tracks.data());
    sum.planes += r.timings_ms.planes;
    sum.clusters += r.timings_ms.clusters;
    sum.matching += r.timings_ms.matching;
    ++n;
    i = i + 1 < d.frames.size() ? i + 1 : 1;
  }
  state.counters["planes_ms"] = sum.planes / static_cast<double>(n);
  state.counters["clusters_ms"] = sum.clusters / static_cast<double>(n);
  state.counters["matching_ms"] = sum.matching / static_cast<double>(n);
  state.counters["templates"] = static_cast<double>(est.matcher().templates().size());
}
void BM_ProcessTrackingFrame(benchmark::State& state) {
  tracking_frame(state, false);
}
void BM_ProcessTrackingFrameWithView(benchmark::State& state) {
  tracking_frame(state, true);
}
BENCHMARK(BM_ProcessTrackingFrameWithView)
    ->Args({1, 3, 1})
    ->Args({1, 10, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_ProcessTrackingFrame)
    ->Args({1, 3, 1})
    ->Args({1, 10, 1})
    ->Args({1, 15, 1})
    ->Args({1, 15, 0})
    ->Args({1, 3, 0})
    ->Args({1, 10, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The first, initialising frame: stochastic ICP of the templates, then the fit's search of
// both hands from every template's named pose. Arguments: the threads; 3 (palm, gun, fist) or
// every gesture template (15); the fit's screen (HandFitParams::screen_iterations 1, the
// default) or none (0: every start runs the whole rigid fit).
void BM_ProcessFirstFrame(benchmark::State& state) {
  const auto& d = data();
  auto p = params(static_cast<int>(state.range(0)));
  p.matcher.fit.fit.screen_iterations = static_cast<int>(state.range(2));
  handpose::HandPoseEstimator est(state.range(1) == 3 ? d.templates : d.gestures, p);
  handpose::StageTimings sum;
  std::int64_t n = 0;
  for (auto _ : state) {
    est.reset();
    const auto& r = est.process(d.frames[0]);
    benchmark::DoNotOptimize(r.tracks.data());
    sum.matching += r.timings_ms.matching;
    ++n;
  }
  state.counters["matching_ms"] = sum.matching / static_cast<double>(n);
}
BENCHMARK(BM_ProcessFirstFrame)
    ->Args({1, 3, 1})
    ->Args({2, 3, 1})
    ->Args({2, 3, 0})
    ->Args({2, 15, 1})
    ->Args({2, 15, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
