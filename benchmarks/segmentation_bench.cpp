// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
//
// Segmentation benchmarks (issue #3): RANSAC plane and remove_planes on a VGA Kinect-like
// frame, DBSCAN, Euclidean clusters and k-means on 20,000 points, each beside a plain
// baseline in the same binary; the geodesic extremity of a person's cluster. See
// benchmarks/README.md.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <deque>
#include <limits>
#include <numbers>
#include <vector>

#include <Eigen/Core>
#include <handpose/matching/geodesic.hpp>
#include <handpose/segmentation.hpp>
#include <support/scenes.hpp>

#include "bench_data.hpp"

namespace {

namespace ht = handpose::test;

constexpr double threshold = 0.01;  // [m] the RANSAC setting
constexpr double eps = 0.01;        // [m] the DBSCAN setting
constexpr std::size_t min_points = 10;

// The VGA frame: wall at 2.0 m turned 10 deg, table, hand and arm at 1.8 m (seed 1).
const ht::Scene& scene() {
  static const ht::Scene s = ht::render(ht::vga_scene_parts(), 1);
  return s;
}

// The wall's true plane (n.p + d = 0 with d >= 0, as PlaneFit reports it).
Eigen::Vector4d true_wall() {
  const double a = 10.0 * std::numbers::pi / 180.0;
  const Eigen::Vector3d n = Eigen::Vector3d(std::sin(a), 0.0, -std::cos(a));
  Eigen::Vector4d p;
  p << -n, n.dot(Eigen::Vector3d(0.0, 0.0, 2.0));
  return p;
}

double normal_error_deg(const Eigen::Vector4d& plane) {
  const double c = std::abs(plane.head<3>().normalized().dot(true_wall().head<3>()));
  return std::acos(std::min(c, 1.0)) * 180.0 / std::numbers::pi;
}

// Three Gaussian blobs (sigma 2 cm) of 6,000 points and 2,000 points of uniform noise in a
// 60 cm cube: 20,000 points (seed 3).
const std::vector<Eigen::Vector3f>& blobs() {
  static const auto pts = ht::blobs(3, 6000, 3, 0.02, 2000, 0.3);
  return pts;
}

// --- RANSAC plane ------------------------------------------------------------------------

// fit_plane_ransac on the VGA frame with `p`, reporting the plane's quality.
void run_ransac(benchmark::State& state, const handpose::PlaneRansacParams& p) {
  const auto& s = scene();
  handpose::PlaneFit fit;
  for (auto _ : state) {
    fit = handpose::fit_plane_ransac(s.points, p);
    benchmark::DoNotOptimize(fit.plane);
  }
  state.counters["normal_err_deg"] = normal_error_deg(fit.plane);
  state.counters["inliers"] = static_cast<double>(fit.inliers.size());
  state.counters["iterations"] = fit.iterations;
}

void BM_PlaneRansac(benchmark::State& state) {
  handpose::PlaneRansacParams p{.distance_threshold = threshold, .seed = 1};
  p.num_threads = static_cast<int>(state.range(0));
  run_ransac(state, p);
}
BENCHMARK(BM_PlaneRansac)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same fit frame after frame on one PlaneRansacWorkspace: its buffers are warm.
void BM_PlaneRansacWorkspace(benchmark::State& state) {
  const auto& s = scene();
  const handpose::PlaneRansacParams p{.distance_threshold = threshold, .seed = 1};
  handpose::PlaneRansacWorkspace ws;
  for (auto _ : state)
    benchmark::DoNotOptimize(handpose::fit_plane_ransac(s.points, p, ws).plane);
  state.counters["normal_err_deg"] = normal_error_deg(ws.result.plane);
  state.counters["inliers"] = static_cast<double>(ws.result.inliers.size());
}
BENCHMARK(BM_PlaneRansacWorkspace)->Unit(benchmark::kMillisecond)->UseRealTime();

// Every one of the 1,000 iterations drawn (confidence 1), as the paper ran it.
void BM_PlaneRansac1000(benchmark::State& state) {
  run_ransac(state, {.distance_threshold = threshold, .confidence = 1.0, .seed = 1});
}
BENCHMARK(BM_PlaneRansac1000)->Unit(benchmark::kMillisecond);

// The baseline: a plain 1,000-iteration loop that scores every sample on every finite point
// (what SACSegmentation and segment_plane do per iteration), no refit.
void BM_PlainRansacLoop1000(benchmark::State& state) {
  const auto& s = scene();
  std::vector<Eigen::Vector3f> pts;
  for (const auto& q : s.points) {
    if (q.allFinite())
      pts.push_back(q);
  }
  Eigen::Vector4d best_plane = Eigen::Vector4d::Zero();
  std::size_t best = 0;
  for (auto _ : state) {
    handpose::Rng rng(1);
    best = 0;
    for (int it = 0; it < 1000; ++it) {
      const auto pick = [&] { return pts[rng.below(pts.size())].cast<double>().eval(); };
      const Eigen::Vector3d a = pick(), b = pick(), c = pick();
      const Eigen::Vector3d n = (b - a).cross(c - a);
      if (n.norm() < 1e-12)
        continue;
      const Eigen::Vector3f nf = n.normalized().cast<float>();
      const float d = -nf.dot(a.cast<float>());
      std::size_t count = 0;
      for (const auto& q : pts)
        count += std::abs(nf.dot(q) + d) <= static_cast<float>(threshold) ? 1 : 0;
      if (count > best) {
        best = count;
        best_plane << nf.cast<double>(), static_cast<double>(d);
      }
    }
    benchmark::DoNotOptimize(best_plane);
  }
  state.counters["normal_err_deg"] = normal_error_deg(best_plane);
  state.counters["inliers"] = static_cast<double>(best);
}
BENCHMARK(BM_PlainRansacLoop1000)->Unit(benchmark::kMillisecond);

// Background removal: the wall and the table peeled off.
// Frame after frame: one PlaneWorkspace reused, as HandPoseEstimator does.
void BM_RemovePlanes(benchmark::State& state) {
  const auto& s = scene();
  handpose::RemovePlanesParams p;
  p.ransac = {.distance_threshold = threshold, .seed = 1};
  handpose::PlaneWorkspace workspace;
  for (auto _ : state) {
    const auto& r = handpose::remove_planes(s.points, p, workspace);
    benchmark::DoNotOptimize(r.remaining.data());
  }
  state.counters["planes"] = static_cast<double>(workspace.result.planes.size());
  state.counters["remaining"] = static_cast<double>(workspace.result.remaining.size());
}
BENCHMARK(BM_RemovePlanes)->Unit(benchmark::kMillisecond);

// A one-off call: every buffer allocated (and page-faulted in) afresh.
void BM_RemovePlanesFresh(benchmark::State& state) {
  const auto& s = scene();
  handpose::RemovePlanesParams p;
  p.ransac = {.distance_threshold = threshold, .seed = 1};
  handpose::PlaneRemoval r;
  for (auto _ : state) {
    r = handpose::remove_planes(s.points, p);
    benchmark::DoNotOptimize(r.remaining.data());
  }
  state.counters["planes"] = static_cast<double>(r.planes.size());
  state.counters["remaining"] = static_cast<double>(r.remaining.size());
}
BENCHMARK(BM_RemovePlanesFresh)->Unit(benchmark::kMillisecond);

// --- Clustering --------------------------------------------------------------------------

// Frame after frame: one ClusterWorkspace reused, as HandPoseEstimator does.
void BM_Dbscan(benchmark::State& state) {
  const handpose::DbscanParams p{
      .eps = eps, .min_points = min_points, .num_threads = static_cast<int>(state.range(0))};
  handpose::ClusterWorkspace workspace;
  handpose::Clustering c;
  for (auto _ : state) {
    c = handpose::cluster_dbscan(blobs(), p, workspace);
    benchmark::DoNotOptimize(c.labels.data());
  }
  state.counters["clusters"] = c.cluster_count;
}
BENCHMARK(BM_Dbscan)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// A one-off call: every buffer allocated (and page-faulted in) afresh.
void BM_DbscanFresh(benchmark::State& state) {
  const handpose::DbscanParams p{.eps = eps, .min_points = min_points};
  handpose::Clustering c;
  for (auto _ : state) {
    c = handpose::cluster_dbscan(blobs(), p);
    benchmark::DoNotOptimize(c.labels.data());
  }
  state.counters["clusters"] = c.cluster_count;
}
BENCHMARK(BM_DbscanFresh)->Unit(benchmark::kMillisecond);

// The baseline: textbook DBSCAN (Ester et al.) with one nanoflann radius query per point.
void BM_PlainNanoflannDbscan(benchmark::State& state) {
  const auto& pts = blobs();
  std::int32_t clusters = 0;
  for (auto _ : state) {
    const bench::PlainNanoflann tree(pts);
    std::vector<std::pair<std::uint32_t, float>> found;
    const auto region = [&](std::size_t i) {
      found.clear();
      handpose::detail::CollectWithin<float, std::pair<std::uint32_t, float>> r(
          static_cast<float>(eps * eps) * (1.0f + 1e-6f), found);
      tree.tree.findNeighbors(r, pts[i].data(), handpose::detail::nanoflann_search_params());
    };
    std::vector<std::int32_t> label(pts.size(), -2);  // -2 unvisited, -1 noise
    clusters = 0;
    std::deque<std::uint32_t> queue;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      if (label[i] != -2)
        continue;
      region(i);
      if (found.size() < min_points) {
        label[i] = -1;
        continue;
      }
      const std::int32_t id = clusters++;
      label[i] = id;
      for (const auto& f : found)
        queue.push_back(f.first);
      while (!queue.empty()) {
        const std::uint32_t j = queue.front();
        queue.pop_front();
        if (label[j] == -1)
          label[j] = id;  // a border point
        if (label[j] != -2)
          continue;
        label[j] = id;
        region(j);
        if (found.size() >= min_points) {
          for (const auto& f : found)
            queue.push_back(f.first);
        }
      }
    }
    benchmark::DoNotOptimize(label.data());
  }
  state.counters["clusters"] = clusters;
}
BENCHMARK(BM_PlainNanoflannDbscan)->Unit(benchmark::kMillisecond);

void BM_EuclideanClusters(benchmark::State& state) {
  const handpose::EuclideanClusterParams p{.tolerance = eps, .min_cluster_size = min_points};
  handpose::ClusterWorkspace workspace;
  handpose::Clustering c;
  for (auto _ : state) {
    c = handpose::euclidean_clusters(blobs(), p, workspace);
    benchmark::DoNotOptimize(c.labels.data());
  }
  state.counters["clusters"] = c.cluster_count;
}
BENCHMARK(BM_EuclideanClusters)->Unit(benchmark::kMillisecond);

void BM_Kmeans(benchmark::State& state) {
  const handpose::KMeansParams p{.k = 3, .seed = 1};
  handpose::Clustering c;
  for (auto _ : state) {
    c = handpose::kmeans(blobs(), p);
    benchmark::DoNotOptimize(c.labels.data());
  }
  state.counters["iterations"] = c.iterations;
}
BENCHMARK(BM_Kmeans)->Unit(benchmark::kMillisecond);

// A wide cluster's second front (ClusterParams::crop_geodesic): a body 40 x 50 cm and an arm
// held out 35 cm, 2 mm apart at 0.6 m (about 53,000 points, an SR305 person cluster's size),
// with the matcher's cells (2 cm, linked within 4 cm).
void BM_GeodesicExtremity(benchmark::State& state) {
  std::vector<Eigen::Vector3f> pts;
  const auto patch = [&](float x0, float x1, float y0, float y1) {
    for (float x = x0; x <= x1; x += 0.002f) {
      for (float y = y0; y <= y1; y += 0.002f)
        pts.emplace_back(x, y, 0.6f + 0.05f * x * y);
    }
  };
  patch(-0.20f, 0.20f, -0.25f, 0.25f);
  patch(-0.55f, -0.20f, -0.02f, 0.02f);
  Eigen::Vector3f end;
  for (auto _ : state) {
    end = handpose::detail::geodesic_extremity(pts, Eigen::Vector3f(0.0f, 0.0f, 0.6f), 0.02, 0.04);
    benchmark::DoNotOptimize(end.data());
  }
  state.counters["points"] = static_cast<double>(pts.size());
  state.counters["end_x"] = end.x();
}
BENCHMARK(BM_GeodesicExtremity)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
