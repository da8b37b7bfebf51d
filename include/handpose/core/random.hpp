// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace handpose {

/// SplitMix64 finaliser: turns (seed + work item) into an independent stream seed.
[[nodiscard]] constexpr std::uint64_t splitmix64(std::uint64_t x) noexcept {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

/// Seeded generator whose draws are identical on every standard library: the engine's output
/// is fixed by the standard, and every distribution is written here (std distributions are
/// implementation-defined). Draw once per statement: argument evaluation order is unspecified.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}

  /// Uniform integer in [0, n), n > 0; unbiased (rejects the short top range).
  std::uint64_t below(std::uint64_t n) {
    const std::uint64_t threshold = (0 - n) % n;
    std::uint64_t x = engine_();
    while (x < threshold)
      x = engine_();
    return x % n;
  }

  /// Uniform double in [0, 1) with 53 random bits.
  double unit() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

  /// Standard normal deviate (Box-Muller; one value per call, the pair's second is discarded
  /// so that every call consumes exactly two engine outputs).
  double normal() {
    const double u1 = 1.0 - unit();  // (0, 1]
    const double u2 = unit();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }

  /// Uniformly distributed unit vector (Marsaglia-free: z uniform in [-1, 1], azimuth uniform).
  Eigen::Vector3d unit_vector() {
    const double z = 2.0 * unit() - 1.0;
    const double phi = 2.0 * std::numbers::pi * unit();
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    return {r * std::cos(phi), r * std::sin(phi), z};
  }

  /// Rotation drawn uniformly from SO(3) by Arvo's method ("Fast random rotation matrices",
  /// Graphics Gems III, 1992): a random rotation about z followed by a Householder reflection
  /// that sends the pole to a uniform direction.
  Eigen::Matrix3d rotation() {
    const double x1 = unit();
    const double x2 = unit();
    const double x3 = unit();
    const double theta = 2.0 * std::numbers::pi * x1;
    const double phi = 2.0 * std::numbers::pi * x2;
    const double z = x3;
    Eigen::Matrix3d Rz;
    Rz << std::cos(theta), std::sin(theta), 0.0, -std::sin(theta), std::cos(theta), 0.0, 0.0, 0.0,
        1.0;
    const Eigen::Vector3d v(std::cos(phi) * std::sqrt(z), std::sin(phi) * std::sqrt(z),
                            std::sqrt(1.0 - z));
    const Eigen::Matrix3d H = Eigen::Matrix3d::Identity() - 2.0 * v * v.transpose();
    return -H * Rz;
  }

  /// Rotation drawn from the uniform distribution on SO(3) restricted to angles <= max_angle
  /// [rad]: a uniform axis and an angle whose density is proportional to 1 - cos(angle), the
  /// angle marginal of the Haar measure. max_angle >= pi gives rotation().
  Eigen::Matrix3d rotation_within(double max_angle) {
    if (max_angle >= std::numbers::pi)
      return rotation();
    const Eigen::Vector3d axis = unit_vector();
    const double u = unit();
    // Invert the CDF F(a) = (a - sin a) / (max - sin max) by bisection (monotone, 60 halvings).
    const double target = u * (max_angle - std::sin(max_angle));
    double lo = 0.0;
    double hi = max_angle;
    for (int i = 0; i < 60; ++i) {
      const double mid = 0.5 * (lo + hi);
      if (mid - std::sin(mid) < target) {
        lo = mid;
      } else {
        hi = mid;
      }
    }
    return Eigen::AngleAxisd(0.5 * (lo + hi), axis).toRotationMatrix();
  }

 private:
  std::mt19937_64 engine_;
};

}  // namespace handpose
