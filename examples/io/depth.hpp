// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// Depth images to organised point clouds (examples and tests; the library has no I/O).

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "png.hpp"

namespace handpose::io {

/// Pinhole intrinsics [px]. The default is the PrimeSense / Kinect v1 one Open3D ships.
struct Intrinsics {
  double fx = 525.0, fy = 525.0, cx = 319.5, cy = 239.5;
};

enum class DepthEncoding {
  u16,  ///< one 16-bit grey sample per pixel, depth = value * scale (0 = no return)
  nyu,  ///< NYU hand dataset: 8-bit RGB, depth [mm] = G * 256 + B
};

struct DepthParams {
  Intrinsics intrinsics{};
  DepthEncoding encoding = DepthEncoding::u16;
  double scale = 0.001;    ///< [m] per unit of the stored value (u16); nyu is always mm
  double min_depth = 0.0;  ///< [m] values at or below are invalid
  /// [m] values at or beyond are invalid (NYU clips its background to a 2001 mm plateau).
  double max_depth = std::numeric_limits<double>::infinity();
};

/// An organised cloud: width x height points, row-major, NaN where the image has no depth.
/// Camera frame: x right, y down, z forward [m].
struct DepthCloud {
  int width = 0;
  int height = 0;
  std::vector<Eigen::Vector3f> points;
};

/// Back-projects a depth image: x = (u - cx) z / fx, y = (v - cy) z / fy.
/// @throws std::invalid_argument when the image does not fit the encoding
inline DepthCloud depth_to_cloud(const Image& img, const DepthParams& p,
                                 const std::string& name = "depth image") {
  if (p.encoding == DepthEncoding::u16 && img.channels != 1)
    throw std::invalid_argument(name + ": u16 depth needs a 1-channel image, this has " +
                                std::to_string(img.channels) + " (try --depth-encoding nyu)");
  if (p.encoding == DepthEncoding::u16 && img.bit_depth != 16)
    throw std::invalid_argument(name + ": u16 depth needs 16-bit samples, this image has " +
                                std::to_string(img.bit_depth) + "-bit ones");
  if (p.encoding == DepthEncoding::nyu && (img.channels < 3 || img.bit_depth != 8))
    throw std::invalid_argument(name + ": nyu depth needs an 8-bit RGB image");
  const Intrinsics& k = p.intrinsics;
  if (!(k.fx > 0.0) || !(k.fy > 0.0) || !(p.scale > 0.0) || !std::isfinite(k.fx) ||
      !std::isfinite(k.fy) || !std::isfinite(k.cx) || !std::isfinite(k.cy) ||
      !std::isfinite(p.scale))
    throw std::invalid_argument(name + ": fx, fy and the depth scale must be > 0 and finite, " +
                                "cx and cy finite");
  if (!(p.min_depth >= 0.0) || !(p.max_depth > p.min_depth))
    throw std::invalid_argument(name + ": need 0 <= min_depth < max_depth");
  DepthCloud out;
  out.width = img.width;
  out.height = img.height;
  out.points.assign(static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height),
                    Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  const double scale = p.encoding == DepthEncoding::nyu ? 0.001 : p.scale;
  for (int v = 0; v < img.height; ++v) {
    for (int u = 0; u < img.width; ++u) {
      const unsigned raw = p.encoding == DepthEncoding::nyu
                               ? unsigned{img.at(u, v, 1)} * 256u + img.at(u, v, 2)
                               : img.at(u, v, 0);
      const double z = raw * scale;
      if (raw == 0 || z <= p.min_depth || z >= p.max_depth)
        continue;
      out.points[static_cast<std::size_t>(v) * static_cast<std::size_t>(img.width) +
                 static_cast<std::size_t>(u)] =
          Eigen::Vector3f(static_cast<float>((u - p.intrinsics.cx) * z / p.intrinsics.fx),
                          static_cast<float>((v - p.intrinsics.cy) * z / p.intrinsics.fy),
                          static_cast<float>(z));
    }
  }
  return out;
}

/// The pinhole intrinsics of an organised cloud (width x height points, row-major, camera
/// frame), recovered from where its points lie: u = fx x / z + cx and v = fy y / z + cy fitted
/// by least squares over the finite points. None when fewer than 100 points are finite or the
/// points are no pinhole image (an RMS reprojection error above `max_rms_px`).
inline std::optional<Intrinsics> organised_intrinsics(std::span<const Eigen::Vector3f> points,
                                                      std::size_t width, std::size_t height,
                                                      double max_rms_px = 0.5) {
  if (width < 2 || height < 2 || points.size() != width * height)
    return std::nullopt;
  // Normal equations of [a 1] (f c)^T = pixel, per axis.
  Eigen::Matrix2d A[2] = {Eigen::Matrix2d::Zero(), Eigen::Matrix2d::Zero()};
  Eigen::Vector2d b[2] = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  std::size_t n = 0;
  const auto each = [&](auto&& take) {
    for (std::size_t v = 0; v < height; ++v) {
      for (std::size_t u = 0; u < width; ++u) {
        const Eigen::Vector3f& p = points[v * width + u];
        if (p.allFinite() && p.z() > 0.0f)
          take(static_cast<double>(u), static_cast<double>(v), Eigen::Vector3d(p.cast<double>()));
      }
    }
  };
  each([&](double u, double v, const Eigen::Vector3d& p) {
    const double px[2] = {u, v}, a[2] = {p.x() / p.z(), p.y() / p.z()};
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector2d row(a[k], 1.0);
      A[k] += row * row.transpose();
      b[k] += row * px[k];
    }
    ++n;
  });
  if (n < 100)
    return std::nullopt;
  const Eigen::Vector2d x = A[0].ldlt().solve(b[0]), y = A[1].ldlt().solve(b[1]);
  if (!x.allFinite() || !y.allFinite() || !(x(0) > 0.0) || !(y(0) > 0.0))
    return std::nullopt;
  double sum = 0.0;
  each([&](double u, double v, const Eigen::Vector3d& p) {
    const double du = x(0) * p.x() / p.z() + x(1) - u, dv = y(0) * p.y() / p.z() + y(1) - v;
    sum += du * du + dv * dv;
  });
  if (!(std::sqrt(sum / static_cast<double>(n)) <= max_rms_px))
    return std::nullopt;
  return Intrinsics{x(0), y(0), x(1), y(1)};
}

}  // namespace handpose::io
