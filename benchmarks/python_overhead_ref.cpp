// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
//
// The C++ side of benchmarks/python_overhead.py: the same calls the script times through the
// Python module, on the same data (the script writes it): ICP of a model onto data, the tree
// built in the call as handpose.icp does; and the frames after the first of one real depth image
// through a fresh estimator set up as handpose.HandPoseEstimator(left_hands=False) is, --frames
// of them per repetition (the same sequence of searches and tracking frames both sides).
//   python_overhead_ref --model M.bin --data D.bin --depth FRAME.png --intrinsics fx,fy,cx,cy
//                       --max-depth Z --frames N [Google Benchmark flags]
// M.bin, D.bin: float32 x, y, z per point, little-endian.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include <handpose/matching.hpp>
#include <handpose/registration.hpp>
#include <handpose/synth.hpp>

#include "common/synthetic.hpp"
#include "io/depth.hpp"
#include "io/png.hpp"

namespace {

struct Inputs {
  std::vector<Eigen::Vector3f> model, data, frame;
};
Inputs inputs;

std::vector<Eigen::Vector3f> read_points(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const std::string bytes{std::istreambuf_iterator<char>(in), {}};
  if (!in.good() && !in.eof())
    throw std::runtime_error(path + ": cannot read");
  std::vector<Eigen::Vector3f> out(bytes.size() / 12);
  for (std::size_t i = 0; i < out.size(); ++i)
    std::memcpy(out[i].data(), bytes.data() + 12 * i, 12);
  return out;
}

void BM_Icp(benchmark::State& state) {
  handpose::IcpResult r;
  for (auto _ : state) {
    const handpose::KdTree tree(inputs.data);
    r = handpose::icp(inputs.model, tree, {.max_iterations = 30, .tolerance = 0.0});
    benchmark::DoNotOptimize(r);
  }
  state.counters["rmse_m"] = r.rmse;
}

void BM_TrackingFrame(benchmark::State& state) {
  handpose::TemplateSet all = handpose::synth::make_templates(), paper;
  for (const auto& t : all.templates)
    if (t.name == "palm" || t.name == "gun" || t.name == "fist")
      paper.add(t);
  handpose::EstimatorParams ep = handpose::examples::estimator_params_for("", 1, 2);
  ep.matcher.gestures = {"palm", "gun", "fist"};
  handpose::HandPoseEstimator est(paper, ep);
  est.process(inputs.frame);  // the first frame's search is not timed
  for (auto _ : state)
    benchmark::DoNotOptimize(est.process(inputs.frame).tracks.size());
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> rest{argv[0]};
  std::string model, data, depth;
  int frames = 30;
  handpose::io::DepthParams dp;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    if (a == "--model" && has) {
      model = argv[++i];
    } else if (a == "--data" && has) {
      data = argv[++i];
    } else if (a == "--depth" && has) {
      depth = argv[++i];
    } else if (a == "--intrinsics" && has) {
      auto& k = dp.intrinsics;
      if (std::sscanf(argv[++i], "%lf,%lf,%lf,%lf", &k.fx, &k.fy, &k.cx, &k.cy) != 4)
        return 2;
    } else if (a == "--frames" && has) {
      frames = std::stoi(argv[++i]);
    } else if (a == "--max-depth" && has) {
      dp.max_depth = std::stod(argv[++i]);
    } else {
      rest.push_back(argv[i]);
    }
  }
  if (model.empty() || data.empty() || depth.empty()) {
    std::fprintf(stderr,
                 "usage: python_overhead_ref --model M.bin --data D.bin --depth F.png "
                 "--intrinsics fx,fy,cx,cy --max-depth Z [benchmark flags]\n");
    return 2;
  }
  inputs.model = read_points(model);
  inputs.data = read_points(data);
  inputs.frame = handpose::io::depth_to_cloud(handpose::io::read_png(depth), dp).points;
  benchmark::RegisterBenchmark("icp", BM_Icp)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("tracking_frame", BM_TrackingFrame)
      ->Unit(benchmark::kMillisecond)
      ->Iterations(frames);
  int n = static_cast<int>(rest.size());
  benchmark::Initialize(&n, rest.data());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
}
