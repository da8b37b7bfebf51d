// SPDX-License-Identifier: BSD-3-Clause
#include <cmath>
#include <vector>

#include <Eigen/Geometry>
#include <handpose/registration/rigid.hpp>
#include <support/catch.hpp>
#include <support/clouds.hpp>

using handpose::estimate_rigid;
using handpose::Status;
using handpose::test::PointXYZ;

namespace {
Eigen::Matrix3Xd apply(const Eigen::Isometry3d& T, const Eigen::Matrix3Xd& m, double s = 1.0) {
  return ((s * T.linear()) * m).colwise() + T.translation();
}
}  // namespace

TEMPLATE_TEST_CASE("estimate_rigid recovers a random transform exactly", "[rigid]",
                   Eigen::Matrix3Xd, Eigen::MatrixX3d, std::vector<Eigen::Vector3d>,
                   std::vector<Eigen::Vector4d>) {
  const auto seed = GENERATE(1u, 2u, 3u, 4u, 5u);
  handpose::Rng rng(seed);
  const Eigen::Matrix3Xd src = handpose::test::random_points(rng, 200);
  const Eigen::Isometry3d T = handpose::test::random_rigid(rng, 2.0);
  const Eigen::Matrix3Xd dst = apply(T, src);
  const auto fit =
      estimate_rigid(handpose::test::as<TestType>(src), handpose::test::as<TestType>(dst));
  REQUIRE(fit.ok());
  CHECK(fit.used_pairs == 200);
  CHECK((fit.T_target_source.matrix() - T.matrix()).norm() < 1e-9);
  CHECK(fit.residual < 1e-10);  // closed form: sum|s'|^2 + sum|t'|^2 - 2 trace, ~17 m^2 each
  CHECK(fit.T_target_source.linear().determinant() == Approx(1.0).margin(1e-12));
}

TEST_CASE("estimate_rigid on float clouds and mixed adaptors", "[rigid]") {
  handpose::Rng rng(8);
  const Eigen::Matrix3Xd src = handpose::test::random_points(rng, 100);
  const Eigen::Isometry3d T = handpose::test::random_rigid(rng, 0.5);
  const Eigen::Matrix3Xd dst = apply(T, src);
  const auto a = handpose::test::as<std::vector<PointXYZ>>(src);
  const auto b = handpose::test::as<Eigen::MatrixX3f>(dst);
  const auto fit = estimate_rigid(a, b);
  REQUIRE(fit.ok());
  CHECK((fit.T_target_source.matrix() - T.matrix()).norm() < 1e-5);
}

TEST_CASE("estimate_rigid agrees with Eigen::umeyama, with and without scale", "[rigid]") {
  const auto seed = GENERATE(11u, 12u, 13u);
  handpose::Rng rng(seed);
  const Eigen::Matrix3Xd src = handpose::test::random_points(rng, 300);
  const Eigen::Isometry3d T = handpose::test::random_rigid(rng, 1.0);
  Eigen::Matrix3Xd dst = apply(T, src, 1.7);
  for (Eigen::Index i = 0; i < dst.cols(); ++i)
    dst.col(i) += handpose::test::gaussian_vector(rng, 0.01);
  const Eigen::Matrix4d with_scale = Eigen::umeyama(src, dst, true);
  const Eigen::Matrix4d without = Eigen::umeyama(src, dst, false);
  const auto s = estimate_rigid(src, dst, {.scaling = handpose::Scaling::uniform});
  const auto r = estimate_rigid(src, dst);
  REQUIRE(s.ok());
  REQUIRE(r.ok());
  CHECK((s.similarity().matrix() - with_scale).norm() < 1e-12);
  CHECK((r.T_target_source.matrix() - without).norm() < 1e-12);
  CHECK(s.scale == Approx(1.7).epsilon(0.01));
  // The paper's closed-form residual equals the directly measured one.
  const double direct = (dst - apply(r.T_target_source, src)).colwise().squaredNorm().sum();
  CHECK(r.residual == Approx(direct).epsilon(1e-9));
  const double direct_s =
      (dst - apply(s.T_target_source, src, s.scale)).colwise().squaredNorm().sum();
  CHECK(s.residual == Approx(direct_s).epsilon(1e-9));
  CHECK(r.rmse == Approx(std::sqrt(direct / 300.0)).epsilon(1e-9));
}

TEST_CASE("estimate_rigid properties: order, inverse, weights", "[rigid]") {
  handpose::Rng rng(21);
  const Eigen::Matrix3Xd src = handpose::test::random_points(rng, 50);
  const Eigen::Isometry3d T = handpose::test::random_rigid(rng, 1.0);
  Eigen::Matrix3Xd dst = apply(T, src);
  for (Eigen::Index i = 0; i < dst.cols(); ++i)
    dst.col(i) += handpose::test::gaussian_vector(rng, 0.02);
  const auto ab = estimate_rigid(src, dst);
  const auto ba = estimate_rigid(dst, src);
  CHECK((ab.T_target_source.inverse().matrix() - ba.T_target_source.matrix()).norm() < 1e-9);
  // Invariant to the order of the pairs.
  Eigen::Matrix3Xd src_r = src.rowwise().reverse();
  Eigen::Matrix3Xd dst_r = dst.rowwise().reverse();
  CHECK(
      (estimate_rigid(src_r, dst_r).T_target_source.matrix() - ab.T_target_source.matrix()).norm() <
      1e-12);
  // Integer weights equal repeated pairs; a zero weight drops a pair.
  std::vector<double> w(50, 1.0);
  w[3] = 2.0;
  w[7] = 0.0;
  Eigen::Matrix3Xd src_rep(3, 50), dst_rep(3, 50);
  Eigen::Index k = 0;
  for (Eigen::Index i = 0; i < 50; ++i) {
    if (i == 7)
      continue;
    src_rep.col(k) = src.col(i);
    dst_rep.col(k++) = dst.col(i);
    if (i == 3) {
      src_rep.col(k) = src.col(i);
      dst_rep.col(k++) = dst.col(i);
    }
  }
  const auto weighted = estimate_rigid(src, dst, w);
  const auto repeated = estimate_rigid(src_rep, dst_rep);
  CHECK(weighted.used_pairs == 49);
  CHECK((weighted.T_target_source.matrix() - repeated.T_target_source.matrix()).norm() < 1e-12);
}

TEST_CASE("estimate_rigid keeps det = +1 on mirrored input", "[rigid]") {
  handpose::Rng rng(31);
  const Eigen::Matrix3Xd src = handpose::test::random_points(rng, 100);
  Eigen::Matrix3Xd mirrored = src;
  mirrored.row(0) *= -1.0;  // a reflection: no rotation reproduces it
  const auto fit = estimate_rigid(src, mirrored);
  REQUIRE(fit.ok());
  CHECK(fit.T_target_source.linear().determinant() == Approx(1.0).margin(1e-12));
  const double direct = (mirrored - apply(fit.T_target_source, src)).colwise().squaredNorm().sum();
  CHECK(fit.residual == Approx(direct).epsilon(1e-9));
  CHECK(fit.residual > 0.1);
  // No other rotation does better (the reflection fix gives the optimum).
  for (int k = 0; k < 200; ++k) {
    Eigen::Isometry3d other = fit.T_target_source;
    other.linear() = Eigen::AngleAxisd(0.05, rng.unit_vector()).toRotationMatrix() * other.linear();
    const Eigen::Vector3d cs = src.rowwise().mean();
    const Eigen::Vector3d ct = mirrored.rowwise().mean();
    other.translation() = ct - other.linear() * cs;
    CHECK((mirrored - apply(other, src)).colwise().squaredNorm().sum() >= direct - 1e-12);
  }
}

TEST_CASE("estimate_rigid reports degenerate input instead of guessing", "[rigid][edge]") {
  SECTION("empty") {
    CHECK(estimate_rigid(Eigen::Matrix3Xd(3, 0), Eigen::Matrix3Xd(3, 0)).status ==
          Status::too_few_points);
  }
  SECTION("two pairs") {
    const Eigen::Matrix3Xd two = Eigen::Matrix3Xd::Random(3, 2);
    CHECK(estimate_rigid(two, two).status == Status::too_few_points);
  }
  SECTION("all points equal") {
    const Eigen::Matrix3Xd same = Eigen::Matrix3Xd::Ones(3, 10);
    const auto fit = estimate_rigid(same, same);
    CHECK(fit.status == Status::degenerate);
    CHECK(fit.T_target_source.matrix() == Eigen::Matrix4d::Identity());
  }
  SECTION("collinear points") {
    Eigen::Matrix3Xd line(3, 20);
    for (Eigen::Index i = 0; i < 20; ++i)
      line.col(i) = Eigen::Vector3d(1, 2, 3) * (0.1 * i) + Eigen::Vector3d(5, 0, 0);
    handpose::Rng rng(1);
    const Eigen::Isometry3d T = handpose::test::random_rigid(rng);
    CHECK(estimate_rigid(line, apply(T, line)).status == Status::degenerate);
    // Collinear target, spread source: also undetermined.
    const Eigen::Matrix3Xd spread = handpose::test::random_points(rng, 20);
    CHECK(estimate_rigid(spread, line).status == Status::degenerate);
  }
  SECTION("coplanar points are fine (rank 2)") {
    handpose::Rng rng(2);
    Eigen::Matrix3Xd plane = handpose::test::random_points(rng, 30);
    plane.row(2).setZero();
    const Eigen::Isometry3d T = handpose::test::random_rigid(rng);
    const auto fit = estimate_rigid(plane, apply(T, plane));
    REQUIRE(fit.ok());
    CHECK((fit.T_target_source.matrix() - T.matrix()).norm() < 1e-9);
  }
  SECTION("NaN pairs are skipped and counted") {
    handpose::Rng rng(3);
    Eigen::Matrix3Xd src = handpose::test::random_points(rng, 30);
    const Eigen::Isometry3d T = handpose::test::random_rigid(rng);
    Eigen::Matrix3Xd dst = apply(T, src);
    handpose::test::poison(src, 4);
    handpose::test::poison(dst, 9);
    const auto fit = estimate_rigid(src, dst);
    REQUIRE(fit.ok());
    CHECK(fit.skipped_nonfinite == 2);
    CHECK(fit.used_pairs == 28);
    CHECK((fit.T_target_source.matrix() - T.matrix()).norm() < 1e-9);
  }
  SECTION("far from the origin and tiny") {
    handpose::Rng rng(4);
    for (const double scale : {1e-4, 1e4}) {
      const Eigen::Matrix3Xd src = (handpose::test::random_points(rng, 50) * scale).colwise() +
                                   Eigen::Vector3d::Constant(scale * 10.0);
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = rng.rotation();
      T.translation() = Eigen::Vector3d(1, -2, 3) * scale;
      const auto fit = estimate_rigid(src, apply(T, src));
      REQUIRE(fit.ok());
      CHECK((fit.T_target_source.linear() - T.linear()).norm() < 1e-9);
      CHECK((fit.T_target_source.translation() - T.translation()).norm() < 1e-9 * scale * 20);
    }
  }
  SECTION("caller bugs throw") {
    CHECK_THROWS_AS(estimate_rigid(Eigen::Matrix3Xd(3, 4), Eigen::Matrix3Xd(3, 5)),
                    std::invalid_argument);
    const Eigen::Matrix3Xd a = Eigen::Matrix3Xd::Random(3, 4);
    const std::vector<double> short_w(3, 1.0);
    CHECK_THROWS_AS(estimate_rigid(a, a, short_w), std::invalid_argument);
    const std::vector<double> negative = {1.0, -1.0, 1.0, 1.0};
    CHECK_THROWS_AS(estimate_rigid(a, a, negative), std::invalid_argument);
  }
}
