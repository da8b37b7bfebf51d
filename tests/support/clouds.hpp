// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// Named data generators and cloud converters shared by tests and benchmarks. Every random
// draw is one statement (argument evaluation order is unspecified).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <handpose/cloud.hpp>
#include <handpose/core/random.hpp>

namespace handpose::test {

/// A padded 16-byte point laid out like pcl::PointXYZ (x, y, z, then padding).
struct alignas(16) PointXYZ {
  float x = 0.0f;
  float y = 0.0f;
  float z = 0.0f;
  float padding = 1.0f;
};
static_assert(sizeof(PointXYZ) == 16);

/// A PCL-shaped cloud class: public `points`, width/height, begin/end/size.
struct PclLikeCloud {
  std::vector<PointXYZ> points;
  std::uint32_t width = 0;
  std::uint32_t height = 1;
  [[nodiscard]] auto begin() const { return points.begin(); }
  [[nodiscard]] auto end() const { return points.end(); }
  [[nodiscard]] std::size_t size() const { return points.size(); }
};

inline Eigen::Vector3d uniform_point(Rng& rng, double half_extent) {
  const double x = (2.0 * rng.unit() - 1.0) * half_extent;
  const double y = (2.0 * rng.unit() - 1.0) * half_extent;
  const double z = (2.0 * rng.unit() - 1.0) * half_extent;
  return {x, y, z};
}

inline Eigen::Vector3d gaussian_vector(Rng& rng, double sigma) {
  const double x = rng.normal();
  const double y = rng.normal();
  const double z = rng.normal();
  return sigma * Eigen::Vector3d(x, y, z);
}

/// n points uniform in a cube of the given half extent [m].
inline Eigen::Matrix3Xd random_points(Rng& rng, std::size_t n, double half_extent = 0.5) {
  Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(n));
  for (Eigen::Index i = 0; i < m.cols(); ++i)
    m.col(i) = uniform_point(rng, half_extent);
  return m;
}

/// A random rigid transform: uniform rotation, translation uniform in a cube.
inline Eigen::Isometry3d random_rigid(Rng& rng, double max_translation = 1.0) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = rng.rotation();
  T.translation() = uniform_point(rng, max_translation);
  return T;
}

/// A rotation of `angle` [rad] about a random axis, plus a translation of `distance` [m] in a
/// random direction: a perturbation of known size.
inline Eigen::Isometry3d perturbation(Rng& rng, double angle, double distance) {
  const Eigen::Vector3d axis = rng.unit_vector();
  const Eigen::Vector3d dir = rng.unit_vector();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
  T.translation() = distance * dir;
  return T;
}

/// `count` Gaussian blobs of `per_blob` points (centres uniform in 0.7 x the half extent)
/// plus `noise` points uniform in the cube of half extent `extent`: the clustering data.
inline std::vector<Eigen::Vector3f> blobs(std::uint64_t seed, std::size_t per_blob, int count,
                                          double sigma, std::size_t noise, double extent = 0.3) {
  handpose::Rng rng(seed);
  std::vector<Eigen::Vector3f> pts;
  for (int b = 0; b < count; ++b) {
    const Eigen::Vector3d c = uniform_point(rng, extent * 0.7);
    for (std::size_t i = 0; i < per_blob; ++i)
      pts.push_back((c + gaussian_vector(rng, sigma)).cast<float>());
  }
  for (std::size_t i = 0; i < noise; ++i)
    pts.push_back(uniform_point(rng, extent).cast<float>());
  return pts;
}

/// Height of the "hand-sized smooth surface" at (x, y) [m]: a patch of 18 x 10 cm with two
/// bumps of different size and a twist, so that it has no symmetry ICP could confuse.
inline double hand_surface_height(double x, double y) {
  const auto bump = [](double dx, double dy, double s) {
    return std::exp(-(dx * dx + dy * dy) / (2.0 * s * s));
  };
  return 0.022 * bump(x - 0.03, y + 0.01, 0.028) - 0.014 * bump(x + 0.045, y - 0.015, 0.022) +
         0.15 * x * y + 0.05 * x * x;
}

/// n points drawn uniformly on the hand-sized surface, with isotropic Gaussian noise [m].
inline std::vector<Eigen::Vector3f> hand_surface(std::uint64_t seed, std::size_t n,
                                                 double noise_sigma) {
  Rng rng(seed);
  std::vector<Eigen::Vector3f> pts;
  pts.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = (2.0 * rng.unit() - 1.0) * 0.09;
    const double y = (2.0 * rng.unit() - 1.0) * 0.05;
    const Eigen::Vector3d noise = gaussian_vector(rng, noise_sigma);
    const Eigen::Vector3d p = Eigen::Vector3d(x, y, hand_surface_height(x, y)) + noise;
    pts.push_back(p.cast<float>());
  }
  return pts;
}

/// Centroid of a vector of points.
inline Eigen::Vector3d centroid(const std::vector<Eigen::Vector3f>& pts) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : pts)
    c += p.cast<double>();
  return c / static_cast<double>(pts.size());
}

/// Applies T to every point.
inline std::vector<Eigen::Vector3f> transformed(const std::vector<Eigen::Vector3f>& pts,
                                                const Eigen::Isometry3d& T) {
  std::vector<Eigen::Vector3f> out;
  out.reserve(pts.size());
  for (const auto& p : pts)
    out.push_back((T * p.cast<double>()).cast<float>());
  return out;
}

/// The rotation about `pivot` by `R`, then a translation `t`: x -> R (x - pivot) + pivot + t.
inline Eigen::Isometry3d about(const Eigen::Vector3d& pivot, const Eigen::Matrix3d& R,
                               const Eigen::Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = pivot + t - R * pivot;
  return T;
}

/// Rotation angle [deg] and translation distance [m] between two poses.
struct PoseError {
  double rotation_deg;
  double translation_m;
};
inline PoseError pose_error(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  const Eigen::Matrix3d dR = a.linear().transpose() * b.linear();
  const double c = std::clamp((dR.trace() - 1.0) * 0.5, -1.0, 1.0);
  return {std::acos(c) * 180.0 / std::numbers::pi, (a.translation() - b.translation()).norm()};
}

/// Error of an estimate T_est against the truth, measured as the motion it gives the model's
/// points (rotation angle, and displacement of the model centroid).
inline PoseError pose_error_at(const Eigen::Isometry3d& est, const Eigen::Isometry3d& truth,
                               const Eigen::Vector3d& model_centroid) {
  PoseError e = pose_error(est, truth);
  e.translation_m = (est * model_centroid - truth * model_centroid).norm();
  return e;
}

// ---- converters: one Eigen 3xN matrix into every adaptor type -------------------------------

template <class Cloud>
struct As;

template <class S>
struct As<Eigen::Matrix<S, 3, Eigen::Dynamic>> {
  static Eigen::Matrix<S, 3, Eigen::Dynamic> from(const Eigen::Matrix3Xd& m) { return m.cast<S>(); }
};
template <class S>
struct As<Eigen::Matrix<S, Eigen::Dynamic, 3>> {
  static Eigen::Matrix<S, Eigen::Dynamic, 3> from(const Eigen::Matrix3Xd& m) {
    return m.transpose().cast<S>();
  }
};
template <class S, int D>
struct As<std::vector<Eigen::Matrix<S, D, 1>>> {
  static std::vector<Eigen::Matrix<S, D, 1>> from(const Eigen::Matrix3Xd& m) {
    std::vector<Eigen::Matrix<S, D, 1>> v(static_cast<std::size_t>(m.cols()));
    for (Eigen::Index i = 0; i < m.cols(); ++i) {
      v[static_cast<std::size_t>(i)].setConstant(S(7));  // w must be ignored
      v[static_cast<std::size_t>(i)].template head<3>() = m.col(i).cast<S>();
    }
    return v;
  }
};
template <>
struct As<std::vector<PointXYZ>> {
  static std::vector<PointXYZ> from(const Eigen::Matrix3Xd& m) {
    std::vector<PointXYZ> v(static_cast<std::size_t>(m.cols()));
    for (Eigen::Index i = 0; i < m.cols(); ++i) {
      v[static_cast<std::size_t>(i)] =
          PointXYZ{static_cast<float>(m(0, i)), static_cast<float>(m(1, i)),
                   static_cast<float>(m(2, i)), 1.0f};
    }
    return v;
  }
};
template <>
struct As<PclLikeCloud> {
  static PclLikeCloud from(const Eigen::Matrix3Xd& m) {
    PclLikeCloud c;
    c.points = As<std::vector<PointXYZ>>::from(m);
    c.width = static_cast<std::uint32_t>(c.points.size());
    return c;
  }
};

template <class Cloud>
Cloud as(const Eigen::Matrix3Xd& m) {
  return As<Cloud>::from(m);
}

/// Sets point i of a 3xN matrix to NaN.
inline void poison(Eigen::Matrix3Xd& m, Eigen::Index i) {
  m.col(i).setConstant(std::numeric_limits<double>::quiet_NaN());
}

}  // namespace handpose::test
