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
#include <support/registration_data.hpp>

namespace bench {

using IcpData = handpose::test::SurfacePair;

/// Model and target of the ICP benchmark: 10 deg / 2 cm.
inline IcpData hand_icp_data(std::uint64_t seed = 1, double angle = 10.0 * std::numbers::pi / 180,
                             double distance = 0.02) {
  return handpose::test::hand_pair(seed, angle, distance);
}

/// The stochastic-ICP trial data.
inline IcpData stochastic_trial(std::uint64_t seed, double angle) {
  return handpose::test::rotated_pair(seed, angle);
}

using handpose::test::plain_icp;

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
      nanoflann::L2_Simple_Adaptor<float, Adaptor, float, std::uint32_t>, Adaptor, 3,
      std::uint32_t>;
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
    for (std::size_t i = 0; i < model.size(); ++i)
      matched[i] = target[tree.nearest(Tf * model[i])];
    T = handpose::estimate_rigid(model, matched).T_target_source;
  }
  return T;
}

}  // namespace bench
