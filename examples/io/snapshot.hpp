// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// Pictures of a frame for people (examples only): the cloud seen from the camera, shaded by
// depth, its clusters tinted, and matched templates drawn over it in green (the paper's
// Fig. 6).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "depth.hpp"

namespace handpose::io {

/// The image pixel (u, v) of a camera-frame point [m] by the pinhole `k`; false when it is
/// behind the camera.
inline bool image_pixel(const Eigen::Vector3d& p, const Intrinsics& k, double& u, double& v) {
  if (!(p.z() > 1e-6) || !p.allFinite())
    return false;
  u = k.cx + k.fx * p.x() / p.z();
  v = k.cy + k.fy * p.y() / p.z();
  return true;
}

/// An RGB picture of the camera's image, or of a part of it magnified: image pixel (u, v) lands
/// at ((u - u0) zoom, (v - v0) zoom).
struct Canvas {
  int width = 640;
  int height = 480;
  std::vector<std::uint8_t> rgb;  ///< row-major RGB
  double u0 = 0.0, v0 = 0.0, zoom = 1.0;
  Canvas(int w, int h)
      : width(w),
        height(h),
        rgb(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3, 20) {}
  /// The image's part [u0, u0 + w / zoom) x [v0, v0 + h / zoom), magnified `zoom` times.
  Canvas(int w, int h, double u0_, double v0_, double zoom_) : Canvas(w, h) {
    u0 = u0_;
    v0 = v0_;
    zoom = zoom_;
  }
  /// The radius [canvas px] a cloud point is drawn with: a magnified pixel is a filled square.
  /// A square of 2 r + 1 pixels covers a magnified pixel's zoom, so neighbours leave no gap.
  [[nodiscard]] int point_radius() const {
    return std::max(0, static_cast<int>(std::ceil(0.5 * (zoom - 1.0))));
  }

  void dot(double u, double v, const std::array<std::uint8_t, 3>& c, int radius = 0) {
    const int x0 = static_cast<int>(std::lround(u)), y0 = static_cast<int>(std::lround(v));
    for (int y = y0 - radius; y <= y0 + radius; ++y) {
      for (int x = x0 - radius; x <= x0 + radius; ++x) {
        if (x < 0 || y < 0 || x >= width || y >= height)
          continue;
        auto* px = rgb.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                                 static_cast<std::size_t>(x)) *
                                    3;
        px[0] = c[0];
        px[1] = c[1];
        px[2] = c[2];
      }
    }
  }
  /// Projects a camera-frame point [m] with the pinhole `k` onto the canvas; false when
  /// behind the camera.
  bool project(const Eigen::Vector3d& p, const Intrinsics& k, double& u, double& v) const {
    if (!image_pixel(p, k, u, v))
      return false;
    u = (u - u0) * zoom;
    v = (v - v0) * zoom;
    return true;
  }
};

/// A distinct tint per cluster id (0, 1, ...); noise and background stay grey.
inline std::array<std::uint8_t, 3> cluster_tint(int id) {
  static constexpr std::array<std::array<std::uint8_t, 3>, 6> tints = {{{90, 140, 230},
                                                                        {230, 150, 60},
                                                                        {200, 90, 200},
                                                                        {90, 200, 210},
                                                                        {220, 210, 80},
                                                                        {230, 90, 90}}};
  return tints[static_cast<std::size_t>(id) % tints.size()];
}

/// Draws the cloud (grey by depth between near and far), then the points of `indices` tinted
/// by `labels` (one per index; < 0 left grey).
template <class Points>
void draw_cloud(Canvas& c, const Points& points, const Intrinsics& k,
                std::span<const std::uint32_t> indices, std::span<const std::int32_t> labels,
                double near = 0.4, double far = 4.0) {
  for (const auto& q : points) {
    const Eigen::Vector3d p = q.template cast<double>();
    double u = 0, v = 0;
    if (!c.project(p, k, u, v))
      continue;
    const double t = std::clamp((p.z() - near) / (far - near), 0.0, 1.0);
    const auto g = static_cast<std::uint8_t>(200.0 - 150.0 * t);
    c.dot(u, v, {g, g, g}, c.point_radius());
  }
  for (std::size_t i = 0; i < indices.size() && i < labels.size(); ++i) {
    if (labels[i] < 0)
      continue;
    const Eigen::Vector3d p = points[indices[i]].template cast<double>();
    double u = 0, v = 0;
    if (c.project(p, k, u, v))
      c.dot(u, v, cluster_tint(labels[i]), c.point_radius());
  }
}

/// Draws template points moved by T (model -> camera) in green.
template <class Points>
void draw_template(Canvas& c, const Points& model, const Eigen::Isometry3d& T, const Intrinsics& k,
                   std::array<std::uint8_t, 3> colour = {60, 230, 80}) {
  for (const auto& q : model) {
    double u = 0, v = 0;
    if (c.project(T * q.template cast<double>(), k, u, v))
      c.dot(u, v, colour, c.point_radius() / 2);
  }
}

/// Draws a hand's 21 keypoints [m, camera frame] in the common order (wrist; thumb CMC, MCP,
/// IP, tip; index to little: MCP, PIP, DIP, tip) as a skeleton: each finger's chain from the
/// wrist, in `colour`, the joints as dots.
template <class Keypoints>
void draw_skeleton(Canvas& c, const Keypoints& kp, const Intrinsics& k,
                   std::array<std::uint8_t, 3> colour = {250, 70, 60}) {
  if (kp.size() < 21)
    return;
  const auto segment = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    double ua = 0, va = 0, ub = 0, vb = 0;
    if (!c.project(a, k, ua, va) || !c.project(b, k, ub, vb))
      return;
    const int steps = std::max(1, static_cast<int>(std::hypot(ub - ua, vb - va)));
    for (int s = 0; s <= steps; ++s) {
      const double t = static_cast<double>(s) / steps;
      c.dot(ua + t * (ub - ua), va + t * (vb - va), colour);
    }
  };
  for (std::size_t finger = 0; finger < 5; ++finger) {
    const std::size_t first = 1 + 4 * finger;
    segment(kp[0], kp[first]);
    for (std::size_t j = first; j + 1 < first + 4; ++j)
      segment(kp[j], kp[j + 1]);
  }
  for (std::size_t j = 0; j < 21; ++j) {
    double u = 0, v = 0;
    if (c.project(kp[j], k, u, v))
      c.dot(u, v, {255, 255, 255}, 1 + c.point_radius() / 2);
  }
}

}  // namespace handpose::io
