// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// The registration data of issue #2, shared by tests and benchmarks: a hand-sized smooth
// surface, 3,000 model points onto 15,000 target points with 1 mm noise on each, and the plain
// ICP loop every library is compared with.

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <handpose/registration.hpp>
#include <support/clouds.hpp>

namespace handpose::test {

struct SurfacePair {
  std::vector<Eigen::Vector3f> model;  ///< template, model frame
  std::vector<Eigen::Vector3f> data;   ///< another sampling of the surface, moved by truth
  Eigen::Isometry3d truth;             ///< model -> data
};

/// The ICP setting: the data is the surface moved by `angle` [rad] about a random axis and
/// `distance` [m] in a random direction.
inline SurfacePair hand_pair(std::uint64_t seed, double angle, double distance,
                             std::size_t n_model = 3000, std::size_t n_data = 15000) {
  Rng rng(seed);
  SurfacePair s;
  s.model = hand_surface(seed * 2 + 1, n_model, 0.001);
  s.truth = perturbation(rng, angle, distance);
  s.data = transformed(hand_surface(seed * 2 + 2, n_data, 0.001), s.truth);
  return s;
}

/// The stochastic-ICP trial: the data is the model's surface turned by `angle` about the
/// model's centroid (random axis) and moved by 5 cm (random direction).
inline SurfacePair rotated_pair(std::uint64_t seed, double angle, std::size_t n_model = 3000,
                                std::size_t n_data = 15000) {
  SurfacePair s;
  s.model = hand_surface(seed * 2 + 1, n_model, 0.001);
  Rng rng(seed + 1000);
  const Eigen::Vector3d axis = rng.unit_vector();
  const Eigen::Vector3d dir = rng.unit_vector();
  s.truth = about(centroid(s.model), Eigen::AngleAxisd(angle, axis).toRotationMatrix(), 0.05 * dir);
  s.data = transformed(hand_surface(seed * 2 + 2, n_data, 0.001), s.truth);
  return s;
}

/// Reference ICP written the plain way: 1-NN for every model point through the tree, then
/// Kabsch, `iterations` times, no early stop.
template <class Tree>
Eigen::Isometry3d plain_icp(const std::vector<Eigen::Vector3f>& model, const Tree& tree,
                            int iterations, Eigen::Isometry3d T = Eigen::Isometry3d::Identity()) {
  Eigen::Matrix3Xd src(3, static_cast<Eigen::Index>(model.size()));
  Eigen::Matrix3Xd dst(3, static_cast<Eigen::Index>(model.size()));
  for (std::size_t i = 0; i < model.size(); ++i) {
    src.col(static_cast<Eigen::Index>(i)) = model[i].cast<double>();
  }
  for (int it = 0; it < iterations; ++it) {
    for (std::size_t i = 0; i < model.size(); ++i) {
      const auto nn = tree.nearest(T * src.col(static_cast<Eigen::Index>(i)));
      dst.col(static_cast<Eigen::Index>(i)) = point3d(tree.cloud(), nn->index);
    }
    T = estimate_rigid(src, dst).T_target_source;
  }
  return T;
}

}  // namespace handpose::test
