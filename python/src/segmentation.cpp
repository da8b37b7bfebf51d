// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// handpose.fit_plane_ransac, remove_planes, cluster_dbscan, euclidean_clusters, kmeans,
// voxel_downsample and their results.
#include <optional>
#include <string>
#include <vector>

#include <handpose/cloud/voxel.hpp>
#include <handpose/segmentation/dbscan.hpp>
#include <handpose/segmentation/kmeans.hpp>
#include <handpose/segmentation/plane_ransac.hpp>
#include <handpose/segmentation/remove_planes.hpp>

#include "arrays.hpp"
#include "bindings.hpp"

namespace handpose::python {

namespace {

/// Runs `f(view, indices)` on the points, on the subset `indices` names when it is not None.
template <class F>
auto on_subset(const Points& p, const py::object& indices, F&& f) {
  std::vector<std::uint32_t> subset;
  if (!indices.is_none())
    subset = indices_of(indices, p.size(), "indices");
  const bool all = indices.is_none();
  py::gil_scoped_release free;
  return visit(p, [&](const auto& v) { return f(v, all, std::span<const std::uint32_t>(subset)); });
}

PlaneRansacParams ransac_params(double distance_threshold, int max_iterations, double confidence,
                                std::uint64_t seed, int num_threads, std::size_t scoring_points,
                                int verify_candidates, int refinements) {
  PlaneRansacParams p;
  p.distance_threshold = distance_threshold;
  p.max_iterations = max_iterations;
  p.confidence = confidence;
  p.seed = seed;
  p.num_threads = num_threads;
  p.scoring_points = scoring_points;
  p.verify_candidates = verify_candidates;
  p.refinements = refinements;
  return p;
}

void bind_results(py::module_& m) {
  py::class_<Clustering>(m, "Clustering",
                         "Cluster labels: clusters numbered 0 .. cluster_count - 1 by size, "
                         "largest first; -1 is noise and every non-finite point. One label per "
                         "input point, or per entry of the indices given.")
      .def_property_readonly(
          "labels",
          [](py::object self) { return view_of(self.cast<const Clustering&>().labels, self); },
          "int32 (N,), read-only.")
      .def_readonly("cluster_count", &Clustering::cluster_count)
      .def_property_readonly(
          "sizes",
          [](py::object self) { return view_of(self.cast<const Clustering&>().sizes, self); },
          "uint32 (cluster_count,): points per cluster, descending.")
      .def_property_readonly(
          "centroids",
          [](py::object self) {
            return rows_of<Eigen::Vector3d>(self.cast<const Clustering&>().centroids, self);
          },
          "float64 (cluster_count, 3) [m]: each cluster's mean.")
      .def_readonly("skipped_nonfinite", &Clustering::skipped_nonfinite)
      .def_readonly("iterations", &Clustering::iterations, "kmeans: Lloyd iterations run.")
      .def_property_readonly(
          "status", [](const Clustering& c) { return status_of(c.status); },
          "'ok', 'too_few_points' (no finite point; kmeans: fewer than k) or 'degenerate'.")
      .def(
          "members",
          [](const Clustering& c) {
            py::list out;
            for (const auto& ids : cluster_members(c))
              out.append(
                  py::array_t<std::uint32_t>(static_cast<py::ssize_t>(ids.size()), ids.data()));
            return out;
          },
          "members() -> [uint32 array, ...]: each cluster's positions in the labels, ascending.")
      .def("__repr__", [](const Clustering& c) {
        return "Clustering(status='" + status_of(c.status) +
               "', cluster_count=" + std::to_string(c.cluster_count) +
               ", points=" + std::to_string(c.labels.size()) + ")";
      });

  py::class_<PlaneFit>(m, "PlaneFit", "A plane a x + b y + c z + d = 0 and its inliers.")
      .def_property_readonly(
          "plane",
          [](const PlaneFit& f) {
            py::array_t<double> a(4);
            std::copy(f.plane.data(), f.plane.data() + 4, a.mutable_data());
            return a;
          },
          "float64 (4,): (a, b, c, d) with a unit normal (a, b, c), d [m].")
      .def_property_readonly(
          "inliers",
          [](py::object self) { return view_of(self.cast<const PlaneFit&>().inliers, self); },
          "uint32: the points within distance_threshold, ascending.")
      .def_readonly("iterations", &PlaneFit::iterations, "Minimal samples drawn.")
      .def_readonly("rms_distance", &PlaneFit::rms_distance, "[m] of the inliers to the plane.")
      .def_readonly("skipped_nonfinite", &PlaneFit::skipped_nonfinite)
      .def_property_readonly("status", [](const PlaneFit& f) { return status_of(f.status); })
      .def("__repr__", [](const PlaneFit& f) {
        return "PlaneFit(status='" + status_of(f.status) +
               "', inliers=" + std::to_string(f.inliers.size()) + ")";
      });

  py::class_<PlaneRemoval>(m, "PlaneRemoval", "What remove_planes() peeled off and left.")
      .def_property_readonly(
          "remaining",
          [](py::object self) { return view_of(self.cast<const PlaneRemoval&>().remaining, self); },
          "uint32: the finite points on none of the planes removed, in input order.")
      .def_property_readonly(
          "planes",
          [](py::object self) {
            py::list out;
            for (const auto& p : self.cast<const PlaneRemoval&>().planes)
              out.append(py::cast(&p, py::return_value_policy::reference_internal, self));
            return out;
          },
          "[PlaneFit]: the planes removed, the first found first.")
      .def_readonly("skipped_nonfinite", &PlaneRemoval::skipped_nonfinite)
      .def_property_readonly("status", [](const PlaneRemoval& r) { return status_of(r.status); })
      .def("__repr__", [](const PlaneRemoval& r) {
        return "PlaneRemoval(status='" + status_of(r.status) +
               "', planes=" + std::to_string(r.planes.size()) +
               ", remaining=" + std::to_string(r.remaining.size()) + ")";
      });
}

}  // namespace

void bind_segmentation(py::module_& m) {
  bind_results(m);
  const PlaneRansacParams rd{};
  const RemovePlanesParams pd{};
  const DbscanParams dd{};
  const EuclideanClusterParams ed{};
  const KMeansParams kd{};

  m.def(
      "fit_plane_ransac",
      [](const py::handle& points, double distance_threshold, int max_iterations, double confidence,
         std::uint64_t seed, int num_threads, std::size_t scoring_points, int verify_candidates,
         int refinements) {
        const Points p = points_of(points, "points");
        const PlaneRansacParams params =
            ransac_params(distance_threshold, max_iterations, confidence, seed, num_threads,
                          scoring_points, verify_candidates, refinements);
        py::gil_scoped_release free;
        return visit(p, [&](const auto& v) { return fit_plane_ransac(v, params); });
      },
      py::arg("points"), py::arg("distance_threshold") = rd.distance_threshold,
      py::arg("max_iterations") = rd.max_iterations, py::arg("confidence") = rd.confidence,
      py::arg("seed") = rd.seed, py::arg("num_threads") = rd.num_threads,
      py::arg("scoring_points") = rd.scoring_points,
      py::arg("verify_candidates") = rd.verify_candidates, py::arg("refinements") = rd.refinements,
      "fit_plane_ransac(points, distance_threshold=0.02, ...) -> PlaneFit: the plane with the "
      "most points within distance_threshold [m] (RANSAC, at most max_iterations samples, "
      "stopping at `confidence`; hypotheses scored on scoring_points points, the best "
      "verify_candidates counted on all; `refinements` least-squares refits). The result "
      "does not depend on num_threads.");

  m.def(
      "remove_planes",
      [](const py::handle& points, const py::object& indices, int max_planes,
         std::size_t min_inliers, double min_share, double min_extent, double distance_threshold,
         int max_iterations, double confidence, std::uint64_t seed, int num_threads,
         std::size_t scoring_points, int verify_candidates, int refinements) {
        RemovePlanesParams params;
        params.ransac = ransac_params(distance_threshold, max_iterations, confidence, seed,
                                      num_threads, scoring_points, verify_candidates, refinements);
        params.max_planes = max_planes;
        params.min_inliers = min_inliers;
        params.min_share = min_share;
        params.min_extent = min_extent;
        return on_subset(points_of(points, "points"), indices,
                         [&](const auto& v, bool all, std::span<const std::uint32_t> subset) {
                           return all ? remove_planes(v, params) : remove_planes(v, subset, params);
                         });
      },
      py::arg("points"), py::arg("indices") = py::none(), py::arg("max_planes") = pd.max_planes,
      py::arg("min_inliers") = pd.min_inliers, py::arg("min_share") = pd.min_share,
      py::arg("min_extent") = pd.min_extent,
      py::arg("distance_threshold") = pd.ransac.distance_threshold,
      py::arg("max_iterations") = pd.ransac.max_iterations,
      py::arg("confidence") = pd.ransac.confidence, py::arg("seed") = pd.ransac.seed,
      py::arg("num_threads") = pd.ransac.num_threads,
      py::arg("scoring_points") = pd.ransac.scoring_points,
      py::arg("verify_candidates") = pd.ransac.verify_candidates,
      py::arg("refinements") = pd.ransac.refinements,
      "remove_planes(points, indices=None, max_planes=2, min_inliers=500, min_share=0.05, "
      "min_extent=0, <fit_plane_ransac's parameters>) -> PlaneRemoval: background removal: "
      "peels off up to max_planes planes (plane k fitted with a seed derived from seed and k) "
      "while each holds at least min_inliers points and min_share of the finite points and "
      "spans min_extent [m] across; `remaining` are the points left.");

  m.def(
      "cluster_dbscan",
      [](const py::handle& points, const py::object& indices, double eps, std::size_t min_points,
         int num_threads) {
        const DbscanParams params{.eps = eps, .min_points = min_points, .num_threads = num_threads};
        return on_subset(points_of(points, "points"), indices,
                         [&](const auto& v, bool all, std::span<const std::uint32_t> subset) {
                           return all ? cluster_dbscan(v, params)
                                      : cluster_dbscan(v, subset, params);
                         });
      },
      py::arg("points"), py::arg("indices") = py::none(), py::arg("eps") = dd.eps,
      py::arg("min_points") = dd.min_points, py::arg("num_threads") = dd.num_threads,
      "cluster_dbscan(points, indices=None, eps=0.02, min_points=10, num_threads=1) -> "
      "Clustering: DBSCAN of the (N, 3) points (or of points[indices]) with radius eps [m] "
      "(a distance of exactly eps counts) and min_points within it (itself included) making a "
      "core point. The labels do not depend on num_threads.");

  m.def(
      "euclidean_clusters",
      [](const py::handle& points, const py::object& indices, double tolerance,
         std::size_t min_cluster_size, std::size_t max_cluster_size, int num_threads) {
        const EuclideanClusterParams params{.tolerance = tolerance,
                                            .min_cluster_size = min_cluster_size,
                                            .max_cluster_size = max_cluster_size,
                                            .num_threads = num_threads};
        return on_subset(points_of(points, "points"), indices,
                         [&](const auto& v, bool all, std::span<const std::uint32_t> subset) {
                           return all ? euclidean_clusters(v, params)
                                      : euclidean_clusters(v, subset, params);
                         });
      },
      py::arg("points"), py::arg("indices") = py::none(), py::arg("tolerance") = ed.tolerance,
      py::arg("min_cluster_size") = ed.min_cluster_size,
      py::arg("max_cluster_size") = ed.max_cluster_size, py::arg("num_threads") = ed.num_threads,
      "euclidean_clusters(points, indices=None, tolerance=0.02, min_cluster_size=1, "
      "max_cluster_size=2**32-1, num_threads=1) -> Clustering: PCL's Euclidean cluster "
      "extraction: connected components of points within tolerance [m]; clusters outside the "
      "size bounds are labelled -1.");

  m.def(
      "kmeans",
      [](const py::handle& points, const py::object& indices, int k, int max_iterations,
         double tolerance, std::uint64_t seed, int num_threads) {
        const KMeansParams params{.k = k,
                                  .max_iterations = max_iterations,
                                  .tolerance = tolerance,
                                  .seed = seed,
                                  .num_threads = num_threads};
        return on_subset(points_of(points, "points"), indices,
                         [&](const auto& v, bool all, std::span<const std::uint32_t> subset) {
                           return all ? kmeans(v, params) : kmeans(v, subset, params);
                         });
      },
      py::arg("points"), py::arg("indices") = py::none(), py::arg("k") = kd.k,
      py::arg("max_iterations") = kd.max_iterations, py::arg("tolerance") = kd.tolerance,
      py::arg("seed") = kd.seed, py::arg("num_threads") = kd.num_threads,
      "kmeans(points, indices=None, k=2, max_iterations=100, tolerance=1e-6, seed=0, "
      "num_threads=1) -> Clustering: k-means (k-means++ seeding, Lloyd iterations until no "
      "centre moves farther than tolerance [m]); every finite point gets a cluster, "
      "`centroids` are the means.");

  m.def(
      "voxel_downsample",
      [](const py::handle& points, double leaf) {
        const Points p = points_of(points, "points");
        std::vector<Eigen::Vector3f> out;
        {
          py::gil_scoped_release free;
          out = visit(p, [&](const auto& v) { return voxel_downsample(v, leaf); });
        }
        return array_of(out);
      },
      py::arg("points"), py::arg("leaf"),
      "voxel_downsample(points, leaf) -> float32 (M, 3): the centroid of the finite points in "
      "each cube of side leaf [m].");
}

}  // namespace handpose::python
