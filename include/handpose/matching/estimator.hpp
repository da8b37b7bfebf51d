// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <utility>
#include <vector>

#include <handpose/cloud/concept.hpp>
#include <handpose/core/template_set.hpp>
#include <handpose/matching/matcher.hpp>
#include <handpose/segmentation/dbscan.hpp>
#include <handpose/segmentation/remove_planes.hpp>

namespace handpose {

/// A monotonic clock [ms], read to time a frame's stages (FrameResult::timings_ms): the
/// library reads no clock of its own.
using StageClock = double (*)();

/// Parameters of HandPoseEstimator: the three stages of a frame.
struct EstimatorParams {
  /// Background subtraction: the wall and the table. 15 mm holds the wall's Kinect noise and
  /// depth steps at 2 m; a share of 2% keeps a table seen at a grazing angle at 2 m (farther
  /// away it shrinks, see noise_reference_depth); planes narrower than 40 cm are not
  /// background (an open hand close to the camera is a plane of thousands of points too).
  RemovePlanesParams planes{.ransac = {.distance_threshold = 0.015},
                            .max_planes = 2,
                            .min_inliers = 2000,
                            .min_share = 0.02,
                            .min_extent = 0.4};
  /// What is left is clustered; 15 mm links a hand's points at 1.8 m (pixels 3 mm apart).
  DbscanParams clusters{.eps = 0.015, .min_points = 8};
  MatcherParams matcher{};
  /// [m] A structured-light camera's depth noise and depth steps grow with the square of the
  /// depth: frame by frame, the plane threshold and eps above are scaled by (z / this)^2 when
  /// the frame's median depth z is beyond it (a wall at 2.7 m has steps of 2 cm, which a 15 mm
  /// eps would cut a hand along), and the planes' min_share divided by it (a table's share of
  /// the pixels shrinks as its distance grows: 1.6% at 2.5 m). 0 = fixed thresholds.
  double noise_reference_depth = 2.0;
  /// The frame's median depth is taken over at most this many finite points, at a fixed stride.
  std::size_t noise_samples = 1024;
  /// The largest scale a frame's depth gives (25: a median depth of 10 m, past any depth
  /// camera's range), so that a cloud in other units or far away is still searched with
  /// parameters in their domain.
  double max_noise_scale = 25.0;
  /// A clock to time the stages with (FrameResult::timings_ms); null: the timings stay 0.
  StageClock clock = nullptr;

  /// @throws std::invalid_argument naming the stage and the field out of its domain
  void validate() const {
    planes.validate();
    clusters.validate();
    matcher.validate();
    if (!(noise_reference_depth >= 0.0) || !std::isfinite(noise_reference_depth)) {
      throw std::invalid_argument("EstimatorParams: noise_reference_depth must be >= 0 and finite");
    }
    if (noise_samples < 1)
      throw std::invalid_argument("EstimatorParams: noise_samples must be >= 1");
    if (!(max_noise_scale >= 1.0) || !std::isfinite(max_noise_scale))
      throw std::invalid_argument("EstimatorParams: max_noise_scale must be >= 1 and finite");
    // The farthest frame's parameters must be in their domain too.
    RemovePlanesParams far_planes = planes;
    far_planes.ransac.distance_threshold *= max_noise_scale;
    DbscanParams far_clusters = clusters;
    far_clusters.eps *= max_noise_scale;
    far_planes.validate();
    far_clusters.validate();
  }
};

/// The whole pipeline for one camera: background removal (remove_planes), clustering
/// (cluster_dbscan on what remains) and the PoseMatcher, frame after frame. The same object
/// serves every frame; its buffers grow to the largest frame and are reused.
/// @code
///   handpose::HandPoseEstimator est(handpose::synth::make_templates());
///   for (const auto& frame : frames) {
///     const auto& r = est.process(frame.points);   // organised or not
///     if (const auto* hand = r.track("hand")) use(hand->template_name, hand->T_camera_model);
///   }
/// @endcode
class HandPoseEstimator {
 public:
  /// @throws std::invalid_argument as PoseMatcher, or for invalid parameters
  explicit HandPoseEstimator(TemplateSet templates, EstimatorParams params = {})
      : p_((params.validate(), params)), matcher_(std::move(templates), p_.matcher) {}

  [[nodiscard]] const EstimatorParams& params() const noexcept { return p_; }
  [[nodiscard]] const PoseMatcher& matcher() const noexcept { return matcher_; }
  /// The last frame's background removal: the planes and the cloud indices left.
  [[nodiscard]] const PlaneRemoval& background() const noexcept { return planes_.result; }
  /// The last frame's clusters, one label per index of background().remaining (a Track's
  /// `cluster` is one of these labels).
  [[nodiscard]] const Clustering& clusters() const noexcept { return clusters_; }
  /// The camera image the next clouds come from (intrinsics and size), for the fitted hand:
  /// its forearm is then asked to have data inside the image (FitStageParams::view).
  /// @throws std::invalid_argument for an invalid view (FitView::validate)
  void set_view(const std::optional<FitView>& view) { matcher_.set_view(view); }

  /// A left hand's templates (PoseMatcher::set_left_templates).
  /// @throws std::invalid_argument unless they name the set's templates, in its order
  void set_left_templates(TemplateSet left) { matcher_.set_left_templates(std::move(left)); }

  /// Forgets the tracks; the next frame searches afresh.
  void reset() { matcher_.reset(); }

  /// One frame, taken at time `stamp_s` [s] (the sensor's clock; later frames, later stamps).
  /// Non-finite points (depth holes) are skipped. The result stays valid until the next call.
  /// @throws std::invalid_argument for a stamp that is not finite
  template <point_cloud Cloud>
  const FrameResult& process(const Cloud& cloud, double stamp_s) {
    if (!std::isfinite(stamp_s))
      throw std::invalid_argument("HandPoseEstimator::process: stamp_s must be finite");
    const auto now = [this] { return p_.clock != nullptr ? p_.clock() : 0.0; };
    const double t0 = now();
    const double s = noise_scale(cloud);
    RemovePlanesParams planes = p_.planes;
    planes.ransac.distance_threshold *= s;
    planes.min_share /= s;
    DbscanParams clusters = p_.clusters;
    clusters.eps *= s;
    const PlaneRemoval& background = remove_planes(cloud, planes, planes_);
    const double t1 = now();
    clusters_ = background.remaining.empty()
                    ? Clustering{}
                    : cluster_dbscan(cloud, background.remaining, clusters, workspace_);
    const double t2 = now();
    matcher_.update(cloud, background.remaining, clusters_, result_, stamp_s,
                    !background.planes.empty());
    const double t3 = now();
    result_.timings_ms = {t1 - t0, t2 - t1, t3 - t2, t3 - t0};
    return result_;
  }

  /// One frame of a sensor running at PoseMatcher::frame_rate (30 Hz): frames 1 / 30 s apart
  /// (PoseMatcher::next_stamp).
  template <point_cloud Cloud>
  const FrameResult& process(const Cloud& cloud) {
    return process(cloud, matcher_.next_stamp());
  }

 private:
  // (median depth / noise_reference_depth)^2 within [1, max_noise_scale], the median over at
  // most noise_samples finite points taken at a fixed stride.
  template <point_cloud Cloud>
  double noise_scale(const Cloud& cloud) {
    if (p_.noise_reference_depth <= 0.0)
      return 1.0;
    const std::size_t n = point_count(cloud);
    const std::size_t stride = std::max<std::size_t>(1, n / p_.noise_samples);
    depths_.clear();
    for (std::size_t i = 0; i < n; i += stride) {
      const Eigen::Vector3d p = point3d(cloud, i);
      if (is_finite_point(p))
        depths_.push_back(p.z());
    }
    if (depths_.empty())
      return 1.0;
    const auto mid = depths_.begin() + static_cast<std::ptrdiff_t>(depths_.size() / 2);
    std::nth_element(depths_.begin(), mid, depths_.end());
    const double r = *mid / p_.noise_reference_depth;
    return std::clamp(r * r, 1.0, p_.max_noise_scale);
  }

  EstimatorParams p_;
  std::vector<double> depths_;
  PoseMatcher matcher_;
  ClusterWorkspace workspace_;
  PlaneWorkspace planes_;  // holds background()
  Clustering clusters_;
  FrameResult result_;
};

}  // namespace handpose
