// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// Depth-camera scenes with known parts for the segmentation tests and benchmarks: a pinhole
// camera (Kinect v1 intrinsics by default) ray-cast against bounded planes, spheres and
// capsules, with depth noise that grows with z^2 and random holes (NaN). Every pixel knows
// which part it saw, so "the true wall points" are exact.

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <handpose/core/random.hpp>

namespace handpose::test {

enum class Part : std::uint8_t { none, wall, table, hand, arm };

struct Camera {
  int width = 640, height = 480;
  double fx = 575.8, fy = 575.8, cx = 319.5, cy = 239.5;
};

/// One primitive of a scene. Planes are bounded by |(p - point) . u| <= half_u and
/// |(p - point) . v| <= half_v (infinite when the halves are infinite).
struct Primitive {
  enum class Kind { plane, sphere, capsule } kind;
  Part part;
  Eigen::Vector3d a, b;  // plane: point, normal; sphere: centre; capsule: segment a-b
  double radius = 0.0;
  Eigen::Vector3d u = Eigen::Vector3d::UnitX(), v = Eigen::Vector3d::UnitY();
  double half_u = std::numeric_limits<double>::infinity();
  double half_v = std::numeric_limits<double>::infinity();

  /// The nearest hit distance t > 0 along the unit ray from the origin.
  [[nodiscard]] std::optional<double> hit(const Eigen::Vector3d& dir) const {
    switch (kind) {
      case Kind::plane: {
        const double den = b.dot(dir);
        if (std::abs(den) < 1e-12)
          return std::nullopt;
        const double t = b.dot(a) / den;
        if (!(t > 0.0))
          return std::nullopt;
        const Eigen::Vector3d q = t * dir - a;
        if (std::abs(q.dot(u)) > half_u || std::abs(q.dot(v)) > half_v)
          return std::nullopt;
        return t;
      }
      case Kind::sphere:
        return sphere_hit(dir, a, radius);
      case Kind::capsule: {
        std::optional<double> best = sphere_hit(dir, a, radius);
        const auto s2 = sphere_hit(dir, b, radius);
        if (s2 && (!best || *s2 < *best))
          best = s2;
        // The cylinder part: |(t dir - a) x w|^2 = r^2 with the projection inside [0, L].
        const Eigen::Vector3d w = (b - a).normalized();
        const double len = (b - a).norm();
        const Eigen::Vector3d dp = dir - dir.dot(w) * w;
        const Eigen::Vector3d ap = -a - (-a).dot(w) * w;
        const double qa = dp.squaredNorm();
        const double qb = 2.0 * dp.dot(ap);
        const double qc = ap.squaredNorm() - radius * radius;
        const double disc = qb * qb - 4.0 * qa * qc;
        if (qa > 1e-15 && disc >= 0.0) {
          const double t = (-qb - std::sqrt(disc)) / (2.0 * qa);
          const double along = (t * dir - a).dot(w);
          if (t > 0.0 && along >= 0.0 && along <= len && (!best || t < *best))
            best = t;
        }
        return best;
      }
    }
    return std::nullopt;
  }

  static std::optional<double> sphere_hit(const Eigen::Vector3d& dir, const Eigen::Vector3d& c,
                                          double r) {
    const double bq = dir.dot(c);
    const double disc = bq * bq - (c.squaredNorm() - r * r);
    if (disc < 0.0)
      return std::nullopt;
    const double t = bq - std::sqrt(disc);
    if (!(t > 0.0))
      return std::nullopt;
    return t;
  }
};

inline Primitive plane_part(Part part, const Eigen::Vector3d& point, const Eigen::Vector3d& normal,
                            const Eigen::Vector3d& u = Eigen::Vector3d::UnitX(),
                            double half_u = std::numeric_limits<double>::infinity(),
                            double half_v = std::numeric_limits<double>::infinity()) {
  Primitive p{Primitive::Kind::plane, part, point, normal.normalized()};
  p.u = u.normalized();
  p.v = p.b.cross(p.u).normalized();
  p.half_u = half_u;
  p.half_v = half_v;
  return p;
}
inline Primitive sphere_part(Part part, const Eigen::Vector3d& c, double r) {
  Primitive p{Primitive::Kind::sphere, part, c, c};
  p.radius = r;
  return p;
}
inline Primitive capsule_part(Part part, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                              double r) {
  Primitive p{Primitive::Kind::capsule, part, a, b};
  p.radius = r;
  return p;
}

struct Scene {
  std::vector<Eigen::Vector3f> points;  ///< width x height, row-major; NaN = no depth
  std::vector<Part> parts;              ///< what each pixel saw (none for holes)
  Camera camera;
};

struct SceneNoise {
  double depth_sigma_at_1m = 1.5e-3;  ///< [m] depth noise sigma = this * z^2 (Kinect-like)
  double hole_rate = 0.03;            ///< share of pixels with no depth
  double min_range = 0.5, max_range = 4.0;
};

/// Renders the primitives: each pixel takes the nearest hit, its depth perturbed along z.
inline Scene render(const std::vector<Primitive>& prims, std::uint64_t seed,
                    const SceneNoise& noise = {}, const Camera& cam = {}) {
  Scene s;
  s.camera = cam;
  const auto n = static_cast<std::size_t>(cam.width * cam.height);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  s.points.assign(n, Eigen::Vector3f(nan, nan, nan));
  s.parts.assign(n, Part::none);
  Rng rng(seed);
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const Eigen::Vector3d ray((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
      const Eigen::Vector3d dir = ray.normalized();
      double best = std::numeric_limits<double>::infinity();
      Part part = Part::none;
      for (const auto& p : prims) {
        const auto t = p.hit(dir);
        if (t && *t < best) {
          best = *t;
          part = p.part;
        }
      }
      const double hole = rng.unit();
      const double z_noise = rng.normal();
      if (part == Part::none || hole < noise.hole_rate)
        continue;
      double z = best * dir.z();
      if (z < noise.min_range || z > noise.max_range)
        continue;
      z += noise.depth_sigma_at_1m * z * z * z_noise;
      const auto i = static_cast<std::size_t>(v * cam.width + u);
      s.points[i] = (ray * z).cast<float>();
      s.parts[i] = part;
    }
  }
  return s;
}

/// The benchmark's VGA Kinect-like frame: a wall at 2.0 m (turned 10 deg about y), a table
/// below the camera reaching from 0.8 m to the wall, a hand (palm and fingers) and forearm
/// at 1.8 m. About 298k finite points of 307,200.
inline std::vector<Primitive> vga_scene_parts() {
  const double a = 10.0 * 3.14159265358979323846 / 180.0;
  const Eigen::Vector3d wall_n(std::sin(a), 0.0, -std::cos(a));
  return {
      plane_part(Part::wall, {0.0, 0.0, 2.0}, wall_n),
      plane_part(Part::table, {0.0, 0.45, 1.4}, {0.0, -1.0, 0.0}, Eigen::Vector3d::UnitX(), 0.9,
                 0.6),
      sphere_part(Part::hand, {0.0, 0.0, 1.8}, 0.045),
      capsule_part(Part::hand, {-0.03, -0.04, 1.79}, {-0.035, -0.11, 1.78}, 0.009),
      capsule_part(Part::hand, {0.0, -0.045, 1.79}, {0.0, -0.125, 1.78}, 0.009),
      capsule_part(Part::hand, {0.03, -0.04, 1.79}, {0.035, -0.115, 1.78}, 0.009),
      capsule_part(Part::hand, {-0.05, 0.0, 1.79}, {-0.09, -0.05, 1.78}, 0.010),
      capsule_part(Part::arm, {0.0, 0.05, 1.81}, {0.08, 0.35, 1.86}, 0.035),
  };
}

}  // namespace handpose::test
