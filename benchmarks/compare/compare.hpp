// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// The side-by-side comparison (issue #7): one interface per library, so that handpose, PCL
// and Open3D run interleaved on identical inputs in one process. Each library lives in its own
// translation unit (PCL's and Open3D's headers are heavy and never meet).
//
// A factory converts the inputs to the library's own types once, untimed; what it returns is
// the timed work.

#include <cstddef>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace compare {

using Cloud = std::vector<Eigen::Vector3f>;

struct IcpOut {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();  ///< model -> target
  double rmse = std::numeric_limits<double>::quiet_NaN();
  double fitness = std::numeric_limits<double>::quiet_NaN();
};

/// One target prepared for ICP (its search structure built when the session is made): runs
/// point-to-point ICP of the model for exactly `iterations` from `initial`. With `score`, also
/// the RMSE at the result, the way a user of the library gets it (PCL: getFitnessScore(), one
/// more nearest-neighbour pass; Open3D and handpose: from the result).
class IcpSession {
 public:
  virtual ~IcpSession() = default;
  virtual IcpOut run(const Eigen::Isometry3d& initial, int iterations, bool score) = 0;
};

struct PlaneOut {
  Eigen::Vector4d plane = Eigen::Vector4d::Zero();  ///< n.p + d = 0
  std::size_t inliers = 0;
};

struct Library {
  std::string name;
  std::string version;
  /// Makes an ICP session (timed: it builds the target's search structure). max_distance is
  /// the correspondence bound in metres (+inf = none, where the library allows it).
  std::function<std::function<std::unique_ptr<IcpSession>()>(
      const Cloud& model, const Cloud& target, double max_distance)>
      icp;
  /// RANSAC plane: `iterations` at most; adaptive = the library's default early stop, else
  /// every iteration is drawn.
  std::function<std::function<PlaneOut()>(const Cloud& cloud, double threshold, int iterations,
                                          bool adaptive)>
      plane;
  /// Clustering into labels (-1 = noise or too small): DBSCAN (eps, min_points) and Rusu's
  /// Euclidean cluster extraction (tolerance eps, clusters of at least min_points). Empty
  /// where the library has no such algorithm.
  using Clusterer = std::function<std::function<std::vector<int>()>(const Cloud& cloud, double eps,
                                                                    std::size_t min_points)>;
  Clusterer dbscan;
  Clusterer euclidean;
  /// kd-tree build over data (timed), and 1-NN of every query on a prebuilt tree (timed);
  /// both return the sum of squared nearest distances (or 0 for the build) to compare.
  std::function<std::function<double()>(const Cloud& data)> kd_build;
  std::function<std::function<double()>(const Cloud& data, const Cloud& queries)> kd_query;
  /// Worker threads for what follows (a no-op where the library has none).
  std::function<void(int)> set_threads;
  bool threaded = false;  ///< whether set_threads changes anything
};

#if defined(HANDPOSE_COMPARE_PCL)
Library pcl_library();
#endif
#if defined(HANDPOSE_COMPARE_OPEN3D)
Library open3d_library();
#endif

}  // namespace compare
