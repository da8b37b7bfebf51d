// SPDX-License-Identifier: BSD-3-Clause
#include <cmath>
#include <numbers>

#include <handpose/core/random.hpp>
#include <handpose/detail/math.hpp>
#include <support/catch.hpp>

using handpose::Rng;

TEST_CASE("Rng is reproducible and below() stays in range", "[random][determinism]") {
  Rng a(42), b(42), c(43);
  bool differs = false;
  for (int i = 0; i < 1000; ++i) {
    const auto x = a.below(7);
    CHECK(x == b.below(7));
    CHECK(x < 7);
    differs = differs || x != c.below(7);
  }
  CHECK(differs);
  // The engine's output is fixed by the standard: mt19937_64's 10000th output for the
  // default seed is 9981545732273789042 ([rand.predef]); our seed 5489 reproduces it.
  std::mt19937_64 e(5489u);
  e.discard(9999);
  CHECK(e() == 9981545732273789042ull);
}

TEST_CASE("Rng normal deviates have zero mean and unit variance", "[random]") {
  Rng rng(7);
  double sum = 0.0, sum2 = 0.0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = rng.normal();
    sum += x;
    sum2 += x * x;
  }
  CHECK(std::abs(sum / n) < 0.01);
  CHECK(std::abs(sum2 / n - 1.0) < 0.01);
}

TEST_CASE("Arvo rotations are proper and uniform on SO(3)", "[random]") {
  Rng rng(3);
  Eigen::Matrix3d mean = Eigen::Matrix3d::Zero();
  const int n = 20000;
  int small = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Matrix3d R = rng.rotation();
    CHECK((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-12);
    CHECK(R.determinant() == Approx(1.0).margin(1e-12));
    mean += R;
    // Haar measure: P(angle <= pi/2) = (pi/2 - sin(pi/2)) / pi = 0.1817.
    if (handpose::detail::rotation_angle(R) <= std::numbers::pi / 2)
      ++small;
  }
  mean /= n;
  CHECK(mean.norm() < 0.05);  // E[R] = 0 for the uniform distribution
  CHECK(static_cast<double>(small) / n == Approx(0.5 - 1.0 / std::numbers::pi).margin(0.01));
}

TEST_CASE("rotation_within stays within its bound and follows the Haar angle law", "[random]") {
  Rng rng(11);
  const double max_angle = 0.5;
  int below_half = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double a = handpose::detail::rotation_angle(rng.rotation_within(max_angle));
    CHECK(a <= max_angle + 1e-12);
    if (a <= 0.25)
      ++below_half;
  }
  const double expected = (0.25 - std::sin(0.25)) / (max_angle - std::sin(max_angle));
  CHECK(static_cast<double>(below_half) / n == Approx(expected).margin(0.01));
}
