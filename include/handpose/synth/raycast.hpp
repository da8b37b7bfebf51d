// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

// Ray casting for DepthCamera (camera.hpp): the scene's primitives binned by screen tiles and
// bounded by spheres, so a pixel's ray is tested against the few primitives it may hit.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <handpose/synth/primitives.hpp>

namespace handpose::synth::detail {

/// Primitives binned by the screen tiles their bounding spheres cover, in CSR form; the
/// unbounded ones (infinite planes, or anything reaching behind the eye) are tested everywhere.
struct TileBins {
  static constexpr int tile = 16;
  int tiles_x = 0, tiles_y = 0;
  std::vector<std::uint32_t> start;  // per tile + 1
  std::vector<std::uint16_t> items;
  std::vector<std::uint16_t> everywhere;

  [[nodiscard]] std::pair<const std::uint16_t*, const std::uint16_t*> at(int u, int v) const {
    const int t = (v / tile) * tiles_x + u / tile;
    return {items.data() + start[static_cast<std::size_t>(t)],
            items.data() + start[static_cast<std::size_t>(t) + 1]};
  }
};

/// Bins for an eye at `eye` (on the camera's x axis) looking along +z with the camera's
/// intrinsics; footprints widened by `margin` pixels.
inline TileBins bin_primitives(const std::vector<Primitive>& prims, int width, int height,
                               double fx, double fy, double cx, double cy, double eye_x,
                               double margin) {
  TileBins b;
  b.tiles_x = (width + TileBins::tile - 1) / TileBins::tile;
  b.tiles_y = (height + TileBins::tile - 1) / TileBins::tile;
  const auto tiles = static_cast<std::size_t>(b.tiles_x * b.tiles_y);
  struct Rect {
    int x0, x1, y0, y1;
  };
  std::vector<Rect> rects(prims.size(), Rect{1, 0, 1, 0});
  for (std::size_t k = 0; k < prims.size(); ++k) {
    const auto [c0, r] = prims[k].bounding_sphere();
    const Eigen::Vector3d c(c0.x() - eye_x, c0.y(), c0.z());
    if (!std::isfinite(r) || c.z() - r < 1e-3) {
      b.everywhere.push_back(static_cast<std::uint16_t>(k));
      continue;
    }
    // x / z over the sphere's bounding box is extreme at its corners.
    const double zn = c.z() - r, zf = c.z() + r;
    const double u0 = cx + fx * std::min((c.x() - r) / zn, (c.x() - r) / zf) - margin;
    const double u1 = cx + fx * std::max((c.x() + r) / zn, (c.x() + r) / zf) + margin;
    const double v0 = cy + fy * std::min((c.y() - r) / zn, (c.y() - r) / zf) - margin;
    const double v1 = cy + fy * std::max((c.y() + r) / zn, (c.y() + r) / zf) + margin;
    if (u1 < 0.0 || v1 < 0.0 || u0 > width - 1.0 || v0 > height - 1.0)
      continue;  // off screen
    const auto tx = [&](double u) {
      return std::clamp(static_cast<int>(std::floor(u)) / TileBins::tile, 0, b.tiles_x - 1);
    };
    const auto ty = [&](double v) {
      return std::clamp(static_cast<int>(std::floor(v)) / TileBins::tile, 0, b.tiles_y - 1);
    };
    rects[k] = {tx(std::max(u0, 0.0)), tx(u1), ty(std::max(v0, 0.0)), ty(v1)};
  }
  b.start.assign(tiles + 1, 0);
  for (const Rect& rc : rects) {
    for (int y = rc.y0; y <= rc.y1; ++y) {
      for (int x = rc.x0; x <= rc.x1; ++x)
        ++b.start[static_cast<std::size_t>(y * b.tiles_x + x) + 1];
    }
  }
  for (std::size_t t = 0; t < tiles; ++t)
    b.start[t + 1] += b.start[t];
  b.items.resize(b.start[tiles]);
  std::vector<std::uint32_t> fill(b.start.begin(), b.start.end() - 1);
  for (std::size_t k = 0; k < prims.size(); ++k) {
    const Rect& rc = rects[k];
    for (int y = rc.y0; y <= rc.y1; ++y) {
      for (int x = rc.x0; x <= rc.x1; ++x)
        b.items[fill[static_cast<std::size_t>(y * b.tiles_x + x)]++] =
            static_cast<std::uint16_t>(k);
    }
  }
  return b;
}

/// The primitives of a scene ready for the rays of a camera at the origin and (with shadows)
/// of its projector at (baseline, 0, 0): their bounding spheres and screen bins.
class Raycaster {
 public:
  /// `margin` [px] widens the camera's bins (its rays are jittered); with `shadows` the
  /// projector's rays get bins too.
  Raycaster(const std::vector<Primitive>& prims, int width, int height, double fx, double fy,
            double cx, double cy, double margin, bool shadows, double baseline)
      : prims_(prims),
        width_(width),
        height_(height),
        cam_bins_(bin_primitives(prims, width, height, fx, fy, cx, cy, 0.0, margin)),
        proj_bins_(shadows ? bin_primitives(prims, width, height, fx, fy, cx, cy, baseline, 1.0)
                           : TileBins{}),
        projector_(baseline, 0.0, 0.0) {
    bounds_.reserve(prims.size());
    for (const auto& pr : prims) {
      const auto [c, r] = pr.bounding_sphere();
      bounds_.push_back({c, r * (1.0 + 1e-9) + 1e-9,
                         std::isfinite(r) ? r * r * (1.0 + 1e-8) + 1e-12
                                          : std::numeric_limits<double>::infinity()});
    }
  }

  /// The primitive nearest along the camera ray of direction d (unit) through pixel (u, v),
  /// its hit in `hit`; -1 for none.
  [[nodiscard]] int nearest(int u, int v, const Eigen::Vector3d& d, Hit& hit) const {
    const Eigen::Vector3d origin = Eigen::Vector3d::Zero();
    int k = -1;
    for_each_candidate(cam_bins_, u, v, [&](std::uint16_t j) {
      if (may_hit(j, origin, d, hit.t)) {
        if (const auto h = prims_[j].intersect(origin, d, 1e-9, hit.t)) {
          hit = *h;
          k = j;
        }
      }
      return false;
    });
    return k;
  }

  /// Whether a primitive other than k lies between the projector and P, which the projector
  /// sees at its pixel (pu, pv).
  [[nodiscard]] bool blocked_from_projector(int k, const Eigen::Vector3d& P, int pu, int pv) const {
    // The direction to P is normalised only when some primitive may be in the way.
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    double t_max = 0.0;
    bool blocked = false;
    for_each_candidate(proj_bins_, pu, pv, [&](std::uint16_t j) {
      if (j == k)
        return false;
      if (t_max == 0.0) {
        e = P - projector_;
        const double L = std::sqrt(e.squaredNorm());
        e *= 1.0 / L;
        t_max = L * (1.0 - 1e-7) - 1e-5;
      }
      blocked = may_hit(j, projector_, e, t_max) &&
                prims_[j].intersect(projector_, e, 1e-9, t_max).has_value();
      return blocked;
    });
    return blocked;
  }

  [[nodiscard]] const Eigen::Vector3d& projector() const { return projector_; }

 private:
  struct Bound {
    Eigen::Vector3d c;
    double r, r2;
  };

  /// Whether the ray o + t d, t in (1e-9, t_max), may hit primitive k: its bounding sphere.
  [[nodiscard]] bool may_hit(std::uint16_t k, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                             double t_max) const {
    const Bound& bs = bounds_[k];
    if (!(bs.r2 < std::numeric_limits<double>::infinity()))
      return true;
    const Eigen::Vector3d oc = bs.c - o;
    const double b = oc.dot(d);
    return !(oc.squaredNorm() - b * b > bs.r2 || b - bs.r > t_max || b + bs.r < 0.0);
  }

  /// Calls fn(k) for the primitives a ray through pixel (u, v) of `bins` may hit (all of them
  /// when the pixel is off the image); fn returns true to stop.
  template <class Fn>
  void for_each_candidate(const TileBins& bins, int u, int v, const Fn& fn) const {
    for (const std::uint16_t k : bins.everywhere) {
      if (fn(k))
        return;
    }
    if (u >= 0 && v >= 0 && u < width_ && v < height_) {
      const auto [b, e] = bins.at(u, v);
      for (const std::uint16_t* k = b; k != e; ++k) {
        if (fn(*k))
          return;
      }
    } else {
      for (std::size_t k = 0; k < prims_.size(); ++k) {
        if (fn(static_cast<std::uint16_t>(k)))
          return;
      }
    }
  }

  const std::vector<Primitive>& prims_;
  int width_, height_;
  TileBins cam_bins_, proj_bins_;
  Eigen::Vector3d projector_;
  std::vector<Bound> bounds_;
};

}  // namespace handpose::synth::detail
