// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

// What the articulated fit of the hand (HandFitter) weighs, bounds and stops at.

#include <cmath>
#include <cstddef>
#include <numbers>
#include <stdexcept>
#include <string>

namespace handpose {

/// The pinhole image the points were measured in: intrinsics [px] and size [px].
struct FitView {
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
  int width = 0, height = 0;
  /// Whether a camera-frame point [m] is in front of the camera and projects into the image.
  template <class Vec>
  [[nodiscard]] bool sees(const Vec& p) const {
    if (!(p[2] > 0.0))
      return false;
    const double u = fx * p[0] / p[2] + cx, v = fy * p[1] / p[2] + cy;
    return u >= 0.0 && v >= 0.0 && u < width && v < height;
  }
  void validate() const {
    const auto positive = [](double x) { return x > 0.0 && std::isfinite(x); };
    if (!positive(fx) || !positive(fy) || !std::isfinite(cx) || !std::isfinite(cy) || width < 1 ||
        height < 1)
      throw std::invalid_argument(
          "FitView: fx and fy must be > 0, cx and cy finite, width and height >= 1");
  }
};

/// Parameters of HandFitter: the energy's terms and weights, the scale's bounds, the
/// Levenberg-Marquardt damping and the iterations. Distances in metres.
struct HandFitParams {
  /// Data points used per fit: the cluster is subsampled (every k-th point) to at most this.
  std::size_t max_points = 256;
  int iterations = 20;          ///< Levenberg-Marquardt iterations from a fresh start
  int tracking_iterations = 8;  ///< iterations from the last frame's fit
  double damping = 1e-2;        ///< Marquardt damping: H + damping * diag(H)
  double huber = 0.004;         ///< [m] residuals beyond it weigh less (Huber)
  double outlier = 0.03;        ///< [m] data points farther from the model are ignored
  /// Weight of the model-to-data term (visible model surface without data) against the
  /// data-to-model term; both are means over their points.
  double model_weight = 1.0;
  double model_huber = 0.01;  ///< [m] the model-to-data term's Huber threshold
  /// A model sample this many data spacings (the median distance between neighbouring data
  /// points used) from its nearest data point has data: only the gap beyond counts. The
  /// points are a subsample, so a surface point lies up to about two spacings from one.
  double sample_spacings = 2.5;
  /// With the frame's depth (HandFitter::set_depth), a hand's model sample whose line of
  /// sight meets no surface within `hidden` of it (the background behind, a hole, or outside
  /// the image) lies off the hand's silhouette: its gap counts beyond this many spacings
  /// instead of sample_spacings (the silhouette's edge lies about half a spacing from the
  /// subsample's nearest point), so a part laid over no data cannot hide in the slack.
  double background_spacings = 0.5;
  double arm_slack = 0.015;  ///< [m] how far inside the forearm's capsule the arm may lie
  double covered = 0.01;     ///< [m] a model sample with data this near counts as covered
  /// [m] with the frame's depth (HandFitter::set_depth), a forearm sample whose pixel holds a
  /// surface more than this in front of it is hidden and not asked to have data; a hand's
  /// sample whose pixel holds none within this of it is off the silhouette.
  double hidden = 0.02;
  double min_scale = 0.8;  ///< the global scale's bounds (1 = the model's dimensions)
  double max_scale = 1.25;
  /// Temporal prior [1/rad^2, per DoF] pulling the angles towards the last frame's fit, and
  /// the scale's towards its last value; weights against the mean squared residual [m^2].
  double temporal_angles = 1e-5;
  double temporal_scale = 1e-3;
  /// The hand's own coupling as a soft prior [1/rad^2]: a finger's DIP flexes about 2/3 as
  /// much as its PIP (Rijpkema & Girard 1991), which fixes the last joint of a curled finger
  /// that the camera cannot see.
  double dip_coupling = 4e-5;
  std::size_t min_points = 30;  ///< fewer finite data points: Status::too_few_points
  /// [px] data this near the view's border is where the arm leaves the image (FitView).
  double border_px = 2.0;
  /// A search (HandFitter::search) fits every start rigidly (pose, translation, scale) for
  /// `screen_iterations`; the best `screen_keep` go on to `search_iterations` in all, and the
  /// best `search_keep` of those to `iterations` with every angle free. screen_iterations 0:
  /// no screen, every start runs the whole rigid fit.
  int search_iterations = 6;
  int screen_iterations = 1;
  std::size_t screen_keep = 24;
  std::size_t search_keep = 4;
  /// [rad] the search also places its starts along each long axis turned by +- this about the
  /// line of sight (0: only along the axes): a hand's own axis lies off its cluster's where a
  /// thumb or a finger sticks out sideways (an L, a thumbs-up) or the wrist bends.
  double start_turn = 30.0 * std::numbers::pi / 180.0;

  void validate() const {
    const auto bad = [](const char* field, const char* why) {
      throw std::invalid_argument(std::string("HandFitParams: ") + field + " " + why);
    };
    const auto positive = [](double v) { return v > 0.0 && std::isfinite(v); };
    const auto non_negative = [](double v) { return v >= 0.0 && std::isfinite(v); };
    if (max_points < 1)
      bad("max_points", "must be >= 1");
    if (iterations < 1 || tracking_iterations < 1)
      bad("iterations and tracking_iterations", "must be >= 1");
    if (!non_negative(damping))
      bad("damping", "must be >= 0 and finite");
    if (!positive(huber) || !positive(outlier) || !positive(model_huber) || !positive(covered))
      bad("huber, outlier, model_huber and covered", "must be > 0 and finite");
    if (!non_negative(arm_slack) || !non_negative(sample_spacings) || !non_negative(hidden) ||
        !non_negative(background_spacings))
      bad("arm_slack, sample_spacings, background_spacings and hidden", "must be >= 0 and finite");
    if (!non_negative(model_weight) || !non_negative(temporal_angles) ||
        !non_negative(temporal_scale) || !non_negative(dip_coupling))
      bad("model_weight, temporal_angles, temporal_scale and dip_coupling",
          "must be >= 0 and finite");
    if (!positive(min_scale) || !positive(max_scale) || !(min_scale <= 1.0 && 1.0 <= max_scale))
      bad("min_scale and max_scale", "must be > 0, finite and bracket 1");
    if (!positive(border_px))
      bad("border_px", "must be > 0 and finite");
    if (search_iterations < 1 || search_keep < 1)
      bad("search_iterations and search_keep", "must be >= 1");
    if (screen_iterations < 0 || screen_keep < search_keep)
      bad("screen_iterations and screen_keep", "must be >= 0 and >= search_keep");
    if (!(start_turn >= 0.0 && start_turn < std::numbers::pi / 2))
      bad("start_turn", "must be >= 0 and below pi/2");
    if (min_points < 8)
      bad("min_points", "must be >= 8");
  }
};

}  // namespace handpose
