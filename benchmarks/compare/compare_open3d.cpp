// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// Open3D's side of the comparison: RegistrationICP, SegmentPlane, ClusterDBSCAN, KDTreeFlann.
// Open3D parallelises with OpenMP: set_threads sets its thread count.
#include <omp.h>

#include <open3d/Open3D.h>

#include "compare.hpp"

namespace compare {
namespace {

using open3d::geometry::PointCloud;
namespace reg = open3d::pipelines::registration;

std::shared_ptr<PointCloud> to_open3d(const Cloud& c) {
  auto out = std::make_shared<PointCloud>();
  out->points_.reserve(c.size());
  for (const auto& p : c)
    out->points_.push_back(p.cast<double>());
  return out;
}

class Open3dIcp final : public IcpSession {
 public:
  Open3dIcp(std::shared_ptr<PointCloud> model, std::shared_ptr<PointCloud> target,
            double max_distance)
      : model_(std::move(model)), target_(std::move(target)), max_distance_(max_distance) {}
  IcpOut run(const Eigen::Isometry3d& initial, int iterations, bool) override {
    // RegistrationICP builds its kd-tree of the target on every call (the API takes no tree).
    // Relative fitness and RMSE 0: no early stop, exactly `iterations`.
    const auto r = reg::RegistrationICP(*model_, *target_, max_distance_, initial.matrix(),
                                        reg::TransformationEstimationPointToPoint(false),
                                        reg::ICPConvergenceCriteria(0.0, 0.0, iterations));
    IcpOut out;
    out.T.matrix() = r.transformation_;
    out.rmse = r.inlier_rmse_;
    out.fitness = r.fitness_;
    return out;
  }

 private:
  std::shared_ptr<PointCloud> model_, target_;
  double max_distance_;
};

}  // namespace

Library open3d_library() {
  Library lib;
  lib.name = "Open3D";
  lib.version = OPEN3D_VERSION;
  lib.threaded = true;
  lib.icp = [](const Cloud& model, const Cloud& target, double max_distance) {
    auto m = to_open3d(model);
    auto t = to_open3d(target);
    // Open3D needs a finite bound: "none" becomes 10 m, beyond any cloud here.
    const double bound = std::isfinite(max_distance) ? max_distance : 10.0;
    return std::function<std::unique_ptr<IcpSession>()>(
        [m, t, bound] { return std::unique_ptr<IcpSession>(new Open3dIcp(m, t, bound)); });
  };
  lib.plane = [](const Cloud& cloud, double threshold, int iterations, bool adaptive) {
    auto c = to_open3d(cloud);
    return std::function<PlaneOut()>([c, threshold, iterations, adaptive] {
      // Open3D's default probability (0.99999999) is its adaptive setting; 1.0 draws them all.
      const auto [plane, inliers] = adaptive ? c->SegmentPlane(threshold, 3, iterations)
                                             : c->SegmentPlane(threshold, 3, iterations, 1.0);
      PlaneOut out;
      out.plane = plane;
      out.inliers = inliers.size();
      return out;
    });
  };
  lib.dbscan = [](const Cloud& cloud, double eps, std::size_t min_points) {
    auto c = to_open3d(cloud);
    return std::function<std::vector<int>()>(
        [c, eps, min_points] { return c->ClusterDBSCAN(eps, min_points, false); });
  };
  lib.kd_build = [](const Cloud& data) {
    auto d = to_open3d(data);
    return std::function<double()>([d] {
      open3d::geometry::KDTreeFlann tree(*d);
      return 0.0;
    });
  };
  lib.kd_query = [](const Cloud& data, const Cloud& queries) {
    auto d = to_open3d(data);
    // KDTreeFlann maps the cloud's points without copying them: d must outlive it.
    auto tree = std::make_shared<open3d::geometry::KDTreeFlann>(*d);
    auto q = to_open3d(queries);
    return std::function<double()>([d, tree, q] {
      std::vector<int> idx(1);
      std::vector<double> d2(1);
      double sum = 0.0;
      for (const auto& p : q->points_) {
        if (tree->SearchKNN(p, 1, idx, d2) == 1)
          sum += d2[0];
      }
      return sum;
    });
  };
  lib.set_threads = [](int n) { omp_set_num_threads(n); };
  return lib;
}

}  // namespace compare
