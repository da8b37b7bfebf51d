// SPDX-License-Identifier: BSD-3-Clause
// Issue 23, group 9: the library's numeric edges. Poses and coordinates that are not finite, or
// finite but too large to square, are refused or reported, never undefined behaviour (the
// sanitizer build runs these) and never a result that says ok with an infinite error.
#include <cmath>
#include <limits>
#include <thread>
#include <vector>

#include <Eigen/Geometry>
#include <handpose/cloud.hpp>
#include <handpose/detail/parallel.hpp>
#include <handpose/registration.hpp>
#include <handpose/search.hpp>
#include <support/catch.hpp>
#include <support/registration_data.hpp>

using handpose::Status;
namespace ht = handpose::test;

TEST_CASE("a point is usable when finite and within max_coordinate", "[core]") {
  using V = Eigen::Vector3f;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  CHECK(handpose::is_finite_point(V(1, 2, 3)));
  CHECK(handpose::is_finite_point(V(-4e18f, 4e18f, 0)));
  CHECK_FALSE(handpose::is_finite_point(V(nan, 0, 0)));
  CHECK_FALSE(handpose::is_finite_point(V(0, std::numeric_limits<float>::infinity(), 0)));
  CHECK_FALSE(handpose::is_finite_point(V(0, 0, 1e38f)));  // finite, but its square is not
  CHECK_FALSE(handpose::is_finite_point(Eigen::Vector3d(0, 0, 1e160)));
}

TEST_CASE("ICP refuses a pose that is not finite, or one that overflows the error", "[icp]") {
  const ht::SurfacePair s = ht::hand_pair(3, 0.1, 0.02, 500, 2000);
  const handpose::KdTree tree(s.data);
  for (const double bad : {std::nan(""), std::numeric_limits<double>::infinity()}) {
    Eigen::Isometry3d T = s.truth;
    T.translation().x() = bad;
    const auto r = handpose::icp(s.model, tree, {}, T);
    CHECK(r.status == Status::degenerate);
    CHECK_FALSE(r.ok());
  }
  Eigen::Isometry3d rotation_nan = s.truth;
  rotation_nan.linear()(1, 2) = std::nan("");
  CHECK(handpose::icp(s.model, tree, {}, rotation_nan).status == Status::degenerate);
  // Finite, but 1e30 m away: float squared distances overflow; reported, not ok with inf.
  Eigen::Isometry3d far = s.truth;
  far.translation().z() = 1e30;
  const auto r = handpose::icp(s.model, tree, {}, far);
  CHECK(r.status == Status::degenerate);
  // The truth itself still registers.
  CHECK(handpose::icp(s.model, tree, {}, s.truth).ok());
}

TEST_CASE("points too large to square are skipped like holes", "[icp][search]") {
  std::vector<Eigen::Vector3f> huge;
  for (int i = 0; i < 50; ++i)
    huge.emplace_back(1e38f, 1e38f - 1e32f * static_cast<float>(i), 0.5f * 1e38f);
  const handpose::KdTree tree(huge);
  CHECK(tree.indexed_count() == 0);
  CHECK_FALSE(tree.nearest(Eigen::Vector3f(1e38f, 1e38f, 5e37f)).has_value());
  const auto r = handpose::icp(huge, tree);
  CHECK(r.status == Status::too_few_points);
  CHECK(r.skipped_nonfinite == huge.size());
  // Large but within the bound: found, at a finite squared distance.
  std::vector<Eigen::Vector3f> big;
  for (int i = 0; i < 50; ++i)
    big.emplace_back(1e18f + 1e15f * static_cast<float>(i), -1e18f, 2e18f);
  const handpose::KdTree big_tree(big);
  REQUIRE(big_tree.indexed_count() == big.size());
  const auto hit = big_tree.nearest(Eigen::Vector3f(-1e18f, 1e18f, -2e18f));
  REQUIRE(hit.has_value());
  CHECK(std::isfinite(hit->squared_distance));
}

TEST_CASE("threads are capped by the cores; a parameter names its own struct", "[core]") {
  const std::size_t cores = std::max(1u, std::thread::hardware_concurrency());
  CHECK(handpose::detail::worker_count(5000) == cores);
  CHECK(handpose::detail::worker_count(0) == cores);
  CHECK(handpose::detail::worker_count(1) == 1);
  for (const double bad : {std::nan(""), -1.0, std::numeric_limits<double>::infinity()}) {
    CHECK_THROWS_WITH(handpose::StochasticIcpParams{.tolerance = bad}.validate(),
                      Contains("StochasticIcpParams: tolerance"));
    CHECK_THROWS_WITH(handpose::StochasticIcpParams{.motion_tolerance = bad}.validate(),
                      Contains("StochasticIcpParams: motion_tolerance"));
    CHECK_THROWS_WITH(handpose::IcpParams{.tolerance = bad}.validate(),
                      Contains("IcpParams: tolerance"));
  }
  CHECK_THROWS_WITH(handpose::StochasticIcpParams{.max_correspondence_distance = 0.0}.validate(),
                    Contains("StochasticIcpParams: max_correspondence_distance"));
}
