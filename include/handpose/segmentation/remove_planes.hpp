// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <span>
#include <stdexcept>
#include <vector>

#include <handpose/cloud/concept.hpp>
#include <handpose/core/random.hpp>
#include <handpose/core/status.hpp>
#include <handpose/segmentation/common.hpp>
#include <handpose/segmentation/plane_ransac.hpp>

namespace handpose {

/// Parameters of remove_planes(): background subtraction by peeling off dominant planes.
struct RemovePlanesParams {
  PlaneRansacParams ransac{};  ///< each plane's fit (plane k uses a seed derived from seed, k)
  int max_planes = 2;          ///< a wall and a table in the grasping scenes
  /// A plane is removed only while it holds at least this many points ...
  std::size_t min_inliers = 500;
  /// ... and at least this share of the finite input points ...
  double min_share = 0.05;
  /// ... and its inliers span at least this much [m] across their minor in-plane axis (5th to 95th
  /// percentile; so a long strip such as a forearm and flat hand does not count): a wall or a
  /// table, not an open hand close to the camera. 0 = any size.
  double min_extent = 0.0;

  void validate() const {
    ransac.validate();
    if (max_planes < 0)
      throw std::invalid_argument("RemovePlanesParams: max_planes must be >= 0");
    if (!(min_share >= 0.0 && min_share <= 1.0)) {
      throw std::invalid_argument("RemovePlanesParams: min_share must be in [0, 1]");
    }
    if (!(min_extent >= 0.0) || !std::isfinite(min_extent))
      throw std::invalid_argument("RemovePlanesParams: min_extent must be >= 0 and finite");
  }
};

/// Result of remove_planes().
struct PlaneRemoval {
  /// Cloud indices of the finite input points on none of the removed planes, in input order.
  std::vector<std::uint32_t> remaining;
  std::vector<PlaneFit> planes;            ///< the planes removed, largest (first found) first
  std::size_t skipped_nonfinite = 0;       ///< non-finite input points (not in `remaining`)
  Status status = Status::too_few_points;  ///< too_few_points: no finite input point
  [[nodiscard]] bool ok() const noexcept { return status == Status::ok; }
};

namespace detail {

/// How wide the inliers are [m]: their extent (5th to 95th percentile) along the minor in-plane
/// principal axis, so a long strip at any angle, such as a forearm with its flat hand, is
/// narrow and a wall is wide. Over at most 8,192 inliers taken at a fixed stride.
template <point_cloud Cloud>
double plane_span(const Cloud& cloud, const PlaneFit& fit) {
  const std::size_t n = fit.inliers.size();
  if (n < 2)
    return 0.0;
  const Eigen::Vector3d normal = fit.plane.head<3>();
  const Eigen::Vector3d u = normal.unitOrthogonal();
  const Eigen::Vector3d v = normal.cross(u);
  const std::size_t stride = (n + 8191) / 8192;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  Eigen::Matrix2d second = Eigen::Matrix2d::Zero();
  std::size_t count = 0;
  for (std::size_t k = 0; k < n; k += stride) {
    const Eigen::Vector3d p = point3d(cloud, fit.inliers[k]);
    const Eigen::Vector2d q(p.dot(u), p.dot(v));
    mean += q;
    second += q * q.transpose();
    ++count;
  }
  mean /= static_cast<double>(count);
  const Eigen::Matrix2d cov = second / static_cast<double>(count) - mean * mean.transpose();
  // The major axis is at angle atan2(2 c_uv, c_uu - c_vv) / 2; the minor one across it.
  const double major = 0.5 * std::atan2(2.0 * cov(0, 1), cov(0, 0) - cov(1, 1));
  const Eigen::Vector2d minor(-std::sin(major), std::cos(major));
  // The 5th to 95th percentile along it: a few stray points that happen to lie on the plane
  // (wall speckle on a hand's plane) do not make it wide.
  std::vector<double> t;
  t.reserve(count);
  for (std::size_t k = 0; k < n; k += stride) {
    const Eigen::Vector3d p = point3d(cloud, fit.inliers[k]);
    t.push_back(minor.dot(Eigen::Vector2d(p.dot(u), p.dot(v)) - mean));
  }
  const auto lo = t.begin() + static_cast<std::ptrdiff_t>(t.size() / 20);
  const auto hi = t.begin() + static_cast<std::ptrdiff_t>(t.size() - 1 - t.size() / 20);
  std::nth_element(t.begin(), lo, t.end());
  const double low = *lo;
  std::nth_element(lo + 1, hi, t.end());  // everything from lo + 1 on is >= low
  return *hi - low;
}

/// remove_planes()'s peeling of one plane after another, on the buffers of a PlaneRemoval:
/// fits plane k, and removes it when it holds enough points.
template <point_cloud Cloud>
class PlanePeeler {
 public:
  enum class Peel { removed, kept, not_fitted };

  PlanePeeler(const Cloud& cloud, const RemovePlanesParams& p, PlaneRemoval& out,
              std::vector<std::vector<std::uint32_t>>& spare, PlaneScratch& scratch)
      : cloud_(cloud), p_(p), out_(out), spare_(spare), scratch_(scratch) {
    for (auto& f : out_.planes)
      spare_.push_back(std::move(f.inliers));
    out_.planes.clear();
  }

  /// The points that remain (the finite input once set_finite() has been called).
  [[nodiscard]] std::vector<std::uint32_t>& remaining() { return out_.remaining; }
  /// Whether enough points remain for another plane.
  [[nodiscard]] bool enough_left() const { return out_.remaining.size() >= needed_; }

  /// The input holds `finite` finite points: sets the status and the least plane's size.
  void set_finite(std::size_t finite, std::size_t nonfinite) {
    out_.skipped_nonfinite = nonfinite;
    out_.status = finite == 0 ? Status::too_few_points : Status::ok;
    needed_ = std::max<std::size_t>(
        {p_.min_inliers,
         static_cast<std::size_t>(std::ceil(p_.min_share * static_cast<double>(finite))), 3});
  }

  /// Fits plane k on `input` (the points remaining() holds, or with `whole` the whole cloud,
  /// whose finite points the fit then counts); when it holds enough points it is removed and
  /// remaining() becomes the finite points off it. A kept plane on the whole cloud leaves every
  /// finite point in remaining().
  Peel peel(int k, const PlaneInput<Cloud>& input, bool whole) {
    PlaneRansacParams rp = p_.ransac;
    rp.seed = splitmix64(p_.ransac.seed + static_cast<std::uint64_t>(k));
    PlaneFit fit;
    fit.inliers = take();
    // The points off the plane, in input order, come from the same pass as its inliers.
    std::vector<std::uint32_t> rest = take();
    plane_ransac(input, rp, scratch_, fit, &rest);
    Peel result = Peel::removed;
    if (!fit.ok()) {
      result = Peel::not_fitted;
    } else {
      if (whole)
        set_finite(fit.inliers.size() + rest.size(), fit.skipped_nonfinite);
      if (!large_enough(fit)) {
        result = Peel::kept;
        if (whole) {  // every finite point remains: the plane's and the others, merged
          out_.remaining.resize(fit.inliers.size() + rest.size());
          std::merge(fit.inliers.begin(), fit.inliers.end(), rest.begin(), rest.end(),
                     out_.remaining.begin());
        }
      }
    }
    if (result != Peel::removed) {
      spare_.push_back(std::move(fit.inliers));
      spare_.push_back(std::move(rest));
      return result;
    }
    out_.remaining.swap(rest);
    spare_.push_back(std::move(rest));
    out_.planes.push_back(std::move(fit));
    return result;
  }

  /// A plane parallel to one removed before and within two thresholds of it is that surface's
  /// noisy margin (depth noise beyond the threshold: a wall seen by a noisier sensor).
  [[nodiscard]] bool last_is_margin() const {
    const PlaneFit& f = out_.planes.back();
    for (std::size_t i = 0; i + 1 < out_.planes.size(); ++i) {
      const Eigen::Vector4d& q = out_.planes[i].plane;
      if (f.plane.head<3>().dot(q.head<3>()) > std::cos(5.0 * std::numbers::pi / 180.0) &&
          std::abs(f.plane.w() - q.w()) < 2.0 * p_.ransac.distance_threshold)
        return true;
    }
    return false;
  }

 private:
  std::vector<std::uint32_t> take() {
    std::vector<std::uint32_t> b;
    if (!spare_.empty()) {
      b = std::move(spare_.back());
      spare_.pop_back();
    }
    return b;
  }
  [[nodiscard]] bool large_enough(const PlaneFit& fit) const {
    return fit.inliers.size() >= needed_ &&
           !(p_.min_extent > 0.0 && plane_span(cloud_, fit) < p_.min_extent);
  }

  const Cloud& cloud_;
  const RemovePlanesParams& p_;
  PlaneRemoval& out_;
  std::vector<std::vector<std::uint32_t>>& spare_;
  PlaneScratch& scratch_;
  std::size_t needed_ = 0;
};

/// remove_planes into `out`, reusing its buffers: `in` (the finite input; its ids become the
/// remaining points, and in.ids takes the buffer out.remaining had), `spare` (index buffers,
/// which the last call's planes hand back) and `scratch` (the fits' own). With `from_cloud`
/// the input is the whole cloud and `in` is filled only if needed: the first plane is fitted
/// on the cloud itself (it skips holes as fit_plane_ransac does), and its collect pass finds
/// the finite points off it, so no pass of its own looks for the finite points.
template <point_cloud Cloud>
void remove_planes_into(const Cloud& cloud, FiniteInput& in, bool from_cloud,
                        const RemovePlanesParams& p, PlaneRemoval& out,
                        std::vector<std::vector<std::uint32_t>>& spare, PlaneScratch& scratch) {
  using Peel = typename PlanePeeler<Cloud>::Peel;
  PlanePeeler<Cloud> peeler(cloud, p, out, spare, scratch);
  int k = 0;
  if (from_cloud && p.max_planes > 0) {
    const Peel first = peeler.peel(0, PlaneInput<Cloud>{cloud, {}, point_count(cloud)}, true);
    if (first == Peel::kept)
      return;
    k = first == Peel::removed ? 1 : 0;
  }
  if (k == 0) {  // no plane yet: start from the finite points
    if (from_cloud)
      in.assign(cloud, "remove_planes");
    peeler.remaining().swap(in.ids);
    peeler.set_finite(peeler.remaining().size(), in.skipped_nonfinite);
  }
  // A margin is removed too, but is not one of max_planes (else the wall twice would keep
  // the table).
  int margins = 0;
  for (int distinct = k; distinct < p.max_planes && peeler.enough_left(); ++k) {
    const std::vector<std::uint32_t>& remaining = peeler.remaining();
    const PlaneInput<Cloud> input{cloud, std::span<const std::uint32_t>(remaining),
                                  remaining.size()};
    if (peeler.peel(k, input, false) != Peel::removed)
      break;
    if (peeler.last_is_margin() && margins < p.max_planes)
      ++margins;
    else
      ++distinct;
  }
}

template <point_cloud Cloud>
PlaneRemoval remove_planes(const Cloud& cloud, FiniteInput in, const RemovePlanesParams& p) {
  PlaneRemoval out;
  std::vector<std::vector<std::uint32_t>> spare;
  PlaneScratch scratch;
  remove_planes_into(cloud, in, false, p, out, spare, scratch);
  return out;
}

}  // namespace detail

/// Buffers of remove_planes() kept between calls: pass the same workspace frame after frame
/// and, once it has grown to the largest frame, a call allocates nothing (on this project's VM
/// a 1280 x 1024 frame spent more time in the page faults of fresh buffers than in RANSAC).
/// Holds O(n) memory of the largest input seen; not for two threads at once. `result` is the
/// last call's result; the other members are implementation details.
struct PlaneWorkspace {
  PlaneRemoval result;
  detail::FiniteInput input;
  std::vector<std::vector<std::uint32_t>> spare;
  detail::PlaneScratch ransac;
};

/// The same on cloud[indices]; `remaining` are cloud indices, in the order of `indices`.
/// @throws std::invalid_argument for an index out of range
template <point_cloud Cloud>
[[nodiscard]] PlaneRemoval remove_planes(const Cloud& cloud, std::span<const std::uint32_t> indices,
                                         const RemovePlanesParams& params = {}) {
  params.validate();
  return detail::remove_planes(cloud, detail::FiniteInput::of(cloud, indices, "remove_planes"),
                               params);
}

/// remove_planes() reusing `workspace`'s buffers; the result stays valid until the next call
/// with that workspace. Invalid params or an index out of range throw before anything changes.
template <point_cloud Cloud>
const PlaneRemoval& remove_planes(const Cloud& cloud, const RemovePlanesParams& params,
                                  PlaneWorkspace& workspace) {
  params.validate();
  if (point_count(cloud) > std::numeric_limits<std::uint32_t>::max())
    throw std::invalid_argument(
        "remove_planes: clouds of more than 2^32 - 1 points are not supported");
  detail::remove_planes_into(cloud, workspace.input, true, params, workspace.result,
                             workspace.spare, workspace.ransac);
  return workspace.result;
}

/// The same on cloud[indices], reusing `workspace`.
template <point_cloud Cloud>
const PlaneRemoval& remove_planes(const Cloud& cloud, std::span<const std::uint32_t> indices,
                                  const RemovePlanesParams& params, PlaneWorkspace& workspace) {
  params.validate();
  workspace.input.assign(cloud, indices, "remove_planes");
  detail::remove_planes_into(cloud, workspace.input, false, params, workspace.result,
                             workspace.spare, workspace.ransac);
  return workspace.result;
}

/// Background subtraction: fits the dominant plane (fit_plane_ransac), removes its inliers,
/// and repeats on what is left, up to max_planes planes, while a plane still holds at least
/// min_inliers points and min_share of the finite input. Returns the indices that remain.
/// @code
///   const auto bg = handpose::remove_planes(frame, {.ransac = {.distance_threshold = 0.015}});
///   const auto clusters = handpose::cluster_dbscan(frame, bg.remaining, {.eps = 0.02});
/// @endcode
template <point_cloud Cloud>
[[nodiscard]] PlaneRemoval remove_planes(const Cloud& cloud,
                                         const RemovePlanesParams& params = {}) {
  PlaneWorkspace workspace;
  (void)remove_planes(cloud, params, workspace);
  return std::move(workspace.result);
}

}  // namespace handpose
