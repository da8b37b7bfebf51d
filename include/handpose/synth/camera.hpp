// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <Eigen/Core>
#include <handpose/core/random.hpp>
#include <handpose/synth/primitives.hpp>
#include <handpose/synth/raycast.hpp>

namespace handpose::synth {

/// Axial (depth) noise of the sensor model.
enum class AxialNoise : std::uint8_t {
  none,
  /// sigma = 1.425 mm x z^2 (z in m): Khoshelham & Oude Elberink 2012, about 1.4 mm at 1 m and
  /// 5.7 mm at 2 m.
  khoshelham,
  /// sigma = 1.2 mm + 1.9 mm x (z - 0.4)^2: Nguyen, Izadi & Lovell 2012 (their fit for
  /// surfaces facing the sensor).
  nguyen,
};

/// The published Kinect v1 behaviour, each part switchable. Defaults: the Kinect v1.
struct SensorModel {
  AxialNoise axial = AxialNoise::khoshelham;
  double noise_scale = 1.0;  ///< multiplies the axial and lateral sigmas (0 = noise-free)
  /// Depth from disparity measured in steps of `disparity_step` pixels over a projector-camera
  /// baseline of `baseline` metres: z = fx b / d. At 1.8 m the steps are about 9 mm apart.
  bool quantise = true;
  double baseline = 0.075;        ///< [m] the projector sits at +baseline along the camera's x
  double disparity_step = 0.125;  ///< [px] 1/8 pixel
  /// [px] sigma of the image position a pixel's depth is sampled at (its point is still put on
  /// the pixel's own ray): edges wobble by about this much. 0 = off.
  double lateral_sigma_px = 0.5;
  /// No return where the surface is seen at more than this angle from its normal; 90 = off.
  double max_incidence_deg = 85.0;
  /// No return where the projector, at +baseline along x, cannot see the surface: a shadow on
  /// the background to the left (smaller u, -x) of every foreground edge.
  bool shadows = true;
  double hole_rate = 0.0;  ///< share of pixels dropped at random

  /// No noise, no quantisation, no dropouts: the exact ray-cast surface.
  [[nodiscard]] static SensorModel ideal() {
    SensorModel s;
    s.axial = AxialNoise::none;
    s.noise_scale = 0.0;
    s.quantise = false;
    s.lateral_sigma_px = 0.0;
    s.max_incidence_deg = 90.0;
    s.shadows = false;
    return s;
  }

  /// [m] the axial sigma at depth z (before noise_scale).
  [[nodiscard]] double axial_sigma(double z) const {
    switch (axial) {
      case AxialNoise::khoshelham:
        return 1.425e-3 * z * z;
      case AxialNoise::nguyen:
        return 1.2e-3 + 1.9e-3 * (z - 0.4) * (z - 0.4);
      case AxialNoise::none:
        break;
    }
    return 0.0;
  }

  void validate() const {
    if (!(noise_scale >= 0.0) || !std::isfinite(noise_scale))
      throw std::invalid_argument("SensorModel: noise_scale must be >= 0 and finite");
    if (!(baseline > 0.0) || !std::isfinite(baseline))
      throw std::invalid_argument("SensorModel: baseline must be > 0 and finite");
    if (!(disparity_step > 0.0) || !std::isfinite(disparity_step))
      throw std::invalid_argument("SensorModel: disparity_step must be > 0 and finite");
    if (!(lateral_sigma_px >= 0.0) || lateral_sigma_px > 10.0)
      throw std::invalid_argument("SensorModel: lateral_sigma_px must be in [0, 10]");
    if (!(max_incidence_deg > 0.0 && max_incidence_deg <= 90.0))
      throw std::invalid_argument("SensorModel: max_incidence_deg must be in (0, 90]");
    if (!(hole_rate >= 0.0 && hole_rate <= 1.0))
      throw std::invalid_argument("SensorModel: hole_rate must be in [0, 1]");
  }
};

/// A rendered depth frame: organised, row-major, width x height.
struct DepthFrame {
  int width = 0;
  int height = 0;
  std::vector<Eigen::Vector3f> points;  ///< [m] camera frame; NaN where nothing returns
  std::vector<Label> labels;            ///< what each pixel's point lies on (none where NaN)

  [[nodiscard]] std::size_t finite_count() const {
    return static_cast<std::size_t>(std::count_if(
        points.begin(), points.end(), [](const Eigen::Vector3f& p) { return p.allFinite(); }));
  }
  /// Indices of the finite points with label l.
  [[nodiscard]] std::vector<std::uint32_t> indices_of(Label l) const {
    std::vector<std::uint32_t> out;
    for (std::size_t i = 0; i < labels.size(); ++i) {
      if (labels[i] == l)
        out.push_back(static_cast<std::uint32_t>(i));
    }
    return out;
  }
};

namespace detail {

/// Standard normal deviates from 32 random bits: the quantile function on 1024 knots,
/// interpolated linearly (tails cut at |z| ~ 3.7) and scaled to unit variance: far cheaper
/// than Box-Muller, for a VGA frame's 307,200 draws.
class GaussianTable {
 public:
  GaussianTable() {
    constexpr double tail = 1e-4;
    for (int i = 0; i <= knots; ++i) {
      const double p = std::clamp(static_cast<double>(i) / knots, tail, 1.0 - tail);
      q_[static_cast<std::size_t>(i)] = quantile(p);
    }
    // Variance of the piecewise-linear quantile function, exactly.
    double var = 0.0;
    for (int i = 0; i < knots; ++i) {
      const double a = q_[static_cast<std::size_t>(i)], b = q_[static_cast<std::size_t>(i) + 1];
      var += (a * a + a * b + b * b) / 3.0 / knots;
    }
    const double s = 1.0 / std::sqrt(var);
    for (auto& q : q_)
      q *= s;
  }
  [[nodiscard]] double operator()(std::uint32_t bits) const {
    const std::uint32_t i = bits >> 22;  // 10 bits: the knot
    const double f = static_cast<double>(bits & 0x3fffffu) * 0x1.0p-22;
    return q_[i] + f * (q_[i + 1] - q_[i]);
  }

 private:
  static constexpr int knots = 1024;
  // Newton's method on Phi(z) = erfc(-z / sqrt 2) / 2.
  static double quantile(double p) {
    double z = 0.0;
    for (int it = 0; it < 60; ++it) {
      const double cdf = 0.5 * std::erfc(-z / std::numbers::sqrt2);
      const double pdf = std::exp(-0.5 * z * z) / std::sqrt(2.0 * std::numbers::pi);
      const double step = (cdf - p) / std::max(pdf, 1e-300);
      z -= std::clamp(step, -1.0, 1.0);
      if (std::abs(step) < 1e-12)
        break;
    }
    return z;
  }
  std::array<double, knots + 1> q_{};
};

}  // namespace detail

/// A virtual depth camera; default-constructed it is a Kinect v1 (640 x 480, fx = fy = 575.8,
/// cx = 319.5, cy = 239.5, 0.5-4.0 m) with its sensor model. Camera frame: x right, y down, z
/// forward (the optical axis), metres.
struct DepthCamera {
  int width = 640;
  int height = 480;
  double fx = 575.8, fy = 575.8;
  double cx = 319.5, cy = 239.5;
  double min_range = 0.5;  ///< [m] depth below this gives no return
  double max_range = 4.0;  ///< [m] depth above this gives no return
  SensorModel sensor{};

  /// The same camera without noise, quantisation or dropouts.
  [[nodiscard]] DepthCamera ideal() const {
    DepthCamera c = *this;
    c.sensor = SensorModel::ideal();
    return c;
  }

  void validate() const {
    if (width < 1 || height < 1 || width > 16384 || height > 16384)
      throw std::invalid_argument("DepthCamera: width and height must be in [1, 16384]");
    if (!(fx > 0.0) || !(fy > 0.0) || !std::isfinite(fx) || !std::isfinite(fy))
      throw std::invalid_argument("DepthCamera: fx and fy must be > 0 and finite");
    if (!std::isfinite(cx) || !std::isfinite(cy))
      throw std::invalid_argument("DepthCamera: cx and cy must be finite");
    if (!(min_range >= 0.0) || !(max_range > min_range))
      throw std::invalid_argument("DepthCamera: need 0 <= min_range < max_range");
    sensor.validate();
  }

  /// The pixel (u, v) a camera-frame point projects to.
  [[nodiscard]] Eigen::Vector2d project(const Eigen::Vector3d& p) const {
    return {cx + fx * p.x() / p.z(), cy + fy * p.y() / p.z()};
  }

  /// Ray-casts the scene (camera coordinates): the nearest hit per pixel, then the sensor
  /// model. The same scene and seed give the same frame, bit for bit. Pixel (u, v) is entry
  /// v * width + u.
  /// @throws std::invalid_argument for invalid camera parameters or more than 65,535 primitives
  [[nodiscard]] DepthFrame render(const Scene& scene, std::uint64_t seed) const {
    validate();
    const auto& prims = scene.primitives;
    if (prims.size() > 65535)
      throw std::invalid_argument("DepthCamera::render: at most 65,535 primitives");
    DepthFrame f;
    f.width = width;
    f.height = height;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const auto n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
    f.points.assign(n, Eigen::Vector3f(nan, nan, nan));
    f.labels.assign(n, Label::none);
    const SensorModel& s = sensor;
    const double lateral = s.lateral_sigma_px * s.noise_scale;
    // The table's deviates stay within 3.8 sigma: a footprint margin that covers every jitter.
    const detail::Raycaster caster(prims, width, height, fx, fy, cx, cy, 1.0 + 3.8 * lateral,
                                   s.shadows, s.baseline);
    const detail::GaussianTable gauss;
    const double cos_max = std::cos(s.max_incidence_deg * std::numbers::pi / 180.0);
    const bool grazing = s.max_incidence_deg < 90.0;
    const double inv_fx = 1.0 / fx, inv_fy = 1.0 / fy;
    for (int v = 0; v < height; ++v) {
      for (int u = 0; u < width; ++u) {
        const auto i = static_cast<std::size_t>(v) * static_cast<std::size_t>(width) +
                       static_cast<std::size_t>(u);
        // Counter-based draws: pixel i's noise depends on (seed, i) only.
        const std::uint64_t h1 = splitmix64(seed ^ splitmix64(i));
        const std::uint64_t h2 = splitmix64(h1);
        const double ju = lateral > 0.0 ? lateral * gauss(static_cast<std::uint32_t>(h1)) : 0.0;
        const double jv =
            lateral > 0.0 ? lateral * gauss(static_cast<std::uint32_t>(h1 >> 32)) : 0.0;
        const Eigen::Vector3d ray((u + ju - cx) * inv_fx, (v + jv - cy) * inv_fy, 1.0);
        const Eigen::Vector3d d = ray * (1.0 / std::sqrt(ray.squaredNorm()));
        Hit hit;
        const int k = caster.nearest(u, v, d, hit);
        if (k < 0)
          continue;
        if (grazing && std::abs(hit.normal.dot(d)) < cos_max)
          continue;
        const Eigen::Vector3d P = hit.t * d;
        if (s.shadows && in_shadow(caster, prims, k, hit, P, u + ju, v + jv))
          continue;
        const double z = measured_depth(P.z(), h2, gauss);
        if (!(z >= min_range && z <= max_range))
          continue;
        if (s.hole_rate > 0.0 &&
            static_cast<double>(static_cast<std::uint32_t>(h2)) * 0x1.0p-32 < s.hole_rate)
          continue;
        f.points[i] =
            Eigen::Vector3f(static_cast<float>((u - cx) * inv_fx * z),
                            static_cast<float>((v - cy) * inv_fy * z), static_cast<float>(z));
        f.labels[i] = prims[static_cast<std::size_t>(k)].label();
      }
    }
    return f;
  }

 private:
  /// Whether the projector's pattern cannot reach P, the hit of primitive k seen through the
  /// (jittered) pixel (u, v): a convex solid shadows its own points that face away from the
  /// projector (a plane never does); any other primitive between the projector and P shadows P.
  [[nodiscard]] bool in_shadow(const detail::Raycaster& caster, const std::vector<Primitive>& prims,
                               int k, const Hit& hit, const Eigen::Vector3d& P, double u,
                               double v) const {
    if (prims[static_cast<std::size_t>(k)].shape() != Primitive::Shape::plane &&
        hit.normal.dot(caster.projector() - P) <= 0.0)
      return true;
    // P seen from the projector: the same image row, shifted left by the disparity.
    const double pu_f = u - fx * sensor.baseline / P.z();
    const double pv_f = v;
    // Floor of a pixel coordinate (any negative one is off the image anyway).
    const auto pixel = [](double x) { return x >= 0.0 && x < 1e9 ? static_cast<int>(x) : -1; };
    return caster.blocked_from_projector(k, P, pixel(pu_f), pixel(pv_f));
  }

  /// The depth the sensor reports for a true depth z [m]: axial noise (from the random bits
  /// h2), then the disparity quantisation.
  [[nodiscard]] double measured_depth(double z, std::uint64_t h2,
                                      const detail::GaussianTable& gauss) const {
    const SensorModel& s = sensor;
    z += s.noise_scale * s.axial_sigma(z) * gauss(static_cast<std::uint32_t>(h2 >> 32));
    if (s.quantise && z > 0.0) {
      const double disparity = fx * s.baseline / z;
      // Rounded to the nearest step (disparity > 0: truncation after + 0.5 is the floor).
      const double q =
          static_cast<double>(static_cast<std::int64_t>(disparity / s.disparity_step + 0.5)) *
          s.disparity_step;
      z = q > 0.0 ? fx * s.baseline / q : std::numeric_limits<double>::infinity();
    }
    return z;
  }
};

}  // namespace handpose::synth
