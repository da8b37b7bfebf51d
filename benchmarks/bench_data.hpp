// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// The benchmark data of issue #2: a hand-sized smooth surface, 3,000 model points onto 15,000
// target points, 1 mm isotropic noise on each, a known transform of 10 deg / 2 cm. Fixed seeds.

#include <numbers>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <handpose/registration.hpp>
#include <support/clouds.hpp>

namespace bench {

struct IcpData {
  std::vector<Eigen::Vector3f> model;
  std::vector<Eigen::Vector3f> target;
  Eigen::Isometry3d truth;
};

/// Model and target of the ICP benchmark; `angle` [rad] and `distance` [m] of the truth.
inline IcpData hand_icp_data(std::uint64_t seed = 1, double angle = 10.0 * std::numbers::pi / 180,
                             double distance = 0.02) {
  handpose::Rng rng(seed);
  IcpData d;
  d.model = handpose::test::hand_surface(seed * 2 + 1, 3000, 0.001);
  d.truth = handpose::test::perturbation(rng, angle, distance);
  d.target =
      handpose::test::transformed(handpose::test::hand_surface(seed * 2 + 2, 15000, 0.001), d.truth);
  return d;
}

/// The stochastic-ICP trial data: the target is the model's surface turned by `angle` about
/// the model's centroid (random axis) and moved by 5 cm (random direction).
inline IcpData stochastic_trial(std::uint64_t seed, double angle) {
  IcpData d;
  d.model = handpose::test::hand_surface(seed * 2 + 1, 3000, 0.001);
  const Eigen::Vector3d c = handpose::test::centroid(d.model);
  handpose::Rng rng(seed + 1000);
  const Eigen::Vector3d axis = rng.unit_vector();
  const Eigen::Vector3d dir = rng.unit_vector();
  d.truth = handpose::test::about(c, Eigen::AngleAxisd(angle, axis).toRotationMatrix(), 0.05 * dir);
  d.target =
      handpose::test::transformed(handpose::test::hand_surface(seed * 2 + 2, 15000, 0.001), d.truth);
  return d;
}

/// The plain loop every library is compared with: kd-tree 1-NN for every model point, then the
/// closed-form Kabsch step, `iterations` times, no early stop.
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
      dst.col(static_cast<Eigen::Index>(i)) = handpose::point3d(tree.cloud(), nn->index);
    }
    T = handpose::estimate_rigid(src, dst).T_target_source;
  }
  return T;
}

/// A plain nanoflann index straight over std::vector<Eigen::Vector3f> (no wrapper), as a user
/// of nanoflann would write it: the baseline "plain nanoflann 1-NN + Kabsch loop".
struct PlainNanoflann {
  struct Adaptor {
    const std::vector<Eigen::Vector3f>* pts;
    [[nodiscard]] std::size_t kdtree_get_point_count() const { return pts->size(); }
    [[nodiscard]] float kdtree_get_pt(std::size_t i, std::size_t d) const {
      return (*pts)[i][static_cast<Eigen::Index>(d)];
    }
    template <class B>
    bool kdtree_get_bbox(B&) const {
      return false;
    }
  };
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<
      nanoflann::L2_Simple_Adaptor<float, Adaptor, float, std::uint32_t>, Adaptor, 3, std::uint32_t>;
  explicit PlainNanoflann(const std::vector<Eigen::Vector3f>& p)
      : adaptor{&p}, tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(10)) {}
  [[nodiscard]] std::uint32_t nearest(const Eigen::Vector3f& q) const {
    std::uint32_t idx = 0;
    float d2 = 0.0f;
    nanoflann::KNNResultSet<float, std::uint32_t, std::size_t> r(1);
    r.init(&idx, &d2);
    tree.findNeighbors(r, q.data(), handpose::detail::nanoflann_search_params());
    return idx;
  }
  Adaptor adaptor;
  Tree tree;
};

/// The plain loop on PlainNanoflann: `iterations` of 1-NN for every model point + Kabsch.
inline Eigen::Isometry3d plain_nanoflann_icp(const std::vector<Eigen::Vector3f>& model,
                                             const std::vector<Eigen::Vector3f>& target,
                                             int iterations,
                                             Eigen::Isometry3d T = Eigen::Isometry3d::Identity()) {
  const PlainNanoflann tree(target);
  std::vector<Eigen::Vector3f> matched(model.size());
  for (int it = 0; it < iterations; ++it) {
    const Eigen::Isometry3f Tf = T.cast<float>();
    for (std::size_t i = 0; i < model.size(); ++i) matched[i] = target[tree.nearest(Tf * model[i])];
    T = handpose::estimate_rigid(model, matched).T_target_source;
  }
  return T;
}

}  // namespace bench
