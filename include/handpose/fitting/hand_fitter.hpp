// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

// The articulated fit: the 26-DoF hand's global pose, global scale and joint angles fitted to
// a cluster's points by Levenberg-Marquardt with analytic Jacobians of the kinematic chain.
//
// The energy follows htrack (Tagliasacchi et al. 2015) in 3-D: a data-to-model term (every
// data point's signed distance to the nearest part of the model's surface, Huber-weighted,
// far points ignored) and a model-to-data term (the model surface the camera should see,
// sampled, pulled towards its nearest data point, so that a model finger where the cloud has
// none bends away), plus a temporal prior towards the last frame's fit. Joint limits are hard:
// every step is projected into JointLimits, as the global scale into its bounds.
// Correspondences are recomputed every iteration (articulated ICP); the best iterate is kept.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <handpose/cloud/concept.hpp>
#include <handpose/core/status.hpp>
#include <handpose/fitting/fit_params.hpp>
#include <handpose/fitting/fit_energy.hpp>
#include <handpose/fitting/fit_parts.hpp>
#include <handpose/fitting/hand_search.hpp>
#include <handpose/model/hand_model.hpp>

namespace handpose {

/// The fitted hand.
struct HandFit {
  Status status = Status::too_few_points;
  HandPose pose;                                                    ///< within the model's limits
  Eigen::Isometry3d T_camera_hand = Eigen::Isometry3d::Identity();  ///< unscaled rigid pose
  double scale = 1.0;  ///< global scale of the model's dimensions, within the bounds
  Handedness handedness = Handedness::right;
  HandFitResiduals residuals;
  double energy = std::numeric_limits<double>::infinity();  ///< the data terms' [m^2]
  int iterations = 0;
  std::array<Eigen::Vector3d, keypoint_count> keypoints{};  ///< [m] camera frame
  [[nodiscard]] bool ok() const noexcept { return status == Status::ok; }
  /// The start that continues this fit in the next frame.
  [[nodiscard]] HandFitStart start() const { return {pose, T_camera_hand, scale}; }
};

/// Fits a HandModel to points. Holds its scratch: after the first frames a fit allocates
/// nothing. Deterministic (no randomness); one thread per call, so the result is the same for
/// every thread count. Not safe to share between threads.
class HandFitter {
 public:
  /// @throws std::invalid_argument for invalid parameters (HandFitParams::validate)
  explicit HandFitter(HandModel model = HandModel{}, HandFitParams params = {})
      : e_(std::move(model), params) {}

  [[nodiscard]] const HandModel& model() const noexcept { return e_.model(); }
  [[nodiscard]] const HandFitParams& params() const noexcept { return e_.params(); }

  /// The camera's image, when the points come from one: the forearm's samples are asked to
  /// have data inside it, not outside (the arm leaves the image); the hand's are asked
  /// outside it too (a hand is in the image: no data lies beyond its border). Without a view
  /// (the default) the forearm has no model-to-data term. Holds until changed.
  /// @throws std::invalid_argument for an invalid view (FitView::validate)
  void set_view(std::optional<FitView> view) { e_.set_view(view); }
  [[nodiscard]] const std::optional<FitView>& view() const noexcept { return e_.view(); }
  /// The depth image the next fits' points come from, or none (the default): a forearm sample
  /// hidden by a surface in front of it (HandFitParams::hidden) is not asked to have data, and
  /// the frame's point on its line of sight is its data where nearer than the points' nearest
  /// (an arm that runs on outside the points). The image is read in place: its cloud must
  /// outlive the fits. Holds until changed; a view of another size, or none, clears it.
  /// @throws std::invalid_argument for an image without a view or of another size than it
  void set_depth(const std::optional<DepthImage>& depth) { e_.set_depth(depth); }

  /// Fits from `start` the points of `cloud` at `indices` (every point when empty).
  /// too_few_points when fewer than min_points are finite; degenerate when the start is no
  /// rigid pose (not finite, its rotation not orthonormal, or an infinite scale).
  template <point_cloud Cloud>
  [[nodiscard]] HandFit fit(const Cloud& cloud, std::span<const std::uint32_t> indices,
                            const HandFitStart& start) {
    e_.gather(cloud, indices);
    return fit_gathered(start, nullptr, params().iterations);
  }
  /// The best of several starts (the lowest energy; the first of equals).
  template <point_cloud Cloud>
  [[nodiscard]] HandFit fit(const Cloud& cloud, std::span<const std::uint32_t> indices,
                            std::span<const HandFitStart> starts) {
    e_.gather(cloud, indices);
    HandFit best;
    for (const HandFitStart& s : starts) {
      HandFit f = fit_gathered(s, nullptr, params().iterations);
      if (f.ok() && (!best.ok() || f.energy < best.energy))
        best = f;
      else if (!best.ok() && !f.ok())
        best.status = f.status;
    }
    return best;
  }
  /// Searches for the hand in the points from nothing but their shape: every pose of `poses`
  /// placed by search_starts() (along the cluster's long axes and along each turned by
  /// start_turn), and the `extra` starts (a template's rigid pose for example), is fitted
  /// rigidly (pose, translation, scale) for screen_iterations, the best screen_keep on to
  /// search_iterations; the best search_keep of those are then fitted whole for `iterations`;
  /// the lowest energy is kept.
  template <point_cloud Cloud>
  [[nodiscard]] HandFit search(const Cloud& cloud, std::span<const std::uint32_t> indices,
                               std::span<const HandPose> poses,
                               std::span<const HandFitStart> extra = {}) {
    e_.gather(cloud, indices);
    search_starts(e_.data(), e_.model(), poses, starts_, e_.arm_exit(), params().start_turn);
    starts_.insert(starts_.end(), extra.begin(), extra.end());
    coarse_.clear();
    // A screen only where it has starts to drop.
    const int rigid = params().search_iterations;
    const int screen = params().screen_iterations > 0 && starts_.size() > params().screen_keep
                           ? std::min(params().screen_iterations, rigid)
                           : rigid;
    damping_.assign(starts_.size(), params().damping);
    for (std::size_t k = 0; k < starts_.size(); ++k)
      coarse_.push_back(fit_gathered(starts_[k], nullptr, screen, true, &damping_[k]));
    rank_coarse(coarse_.size());
    // One rigid step already tells the starts far from the hand: only the best go on, each
    // where it stopped (its damping too), as if it had never paused.
    if (screen < rigid) {
      const std::size_t keep = params().screen_keep;
      for (std::size_t k = 0; k < keep; ++k) {
        HandFit& c = coarse_[order_[k]];
        if (c.ok())
          c = fit_gathered(c.start(), nullptr, rigid - screen, true, &damping_[order_[k]]);
      }
      rank_coarse(keep);
    }
    HandFit best;
    if (!coarse_.empty())
      best.status = coarse_[order_.front()].status;
    const int more = params().iterations;
    for (std::size_t k = 0; k < std::min(params().search_keep, coarse_.size()); ++k) {
      const HandFit& c = coarse_[order_[k]];
      if (!c.ok())
        break;
      HandFit f = fit_gathered(c.start(), nullptr, more);
      if (!best.ok() || f.energy < best.energy)
        best = f;
    }
    return best;
  }

  /// Continues `previous` (tracking): tracking_iterations from its pose, with the temporal
  /// prior towards it.
  template <point_cloud Cloud>
  [[nodiscard]] HandFit track(const Cloud& cloud, std::span<const std::uint32_t> indices,
                              const HandFit& previous) {
    e_.gather(cloud, indices);
    return fit_gathered(previous.start(), &previous, params().tracking_iterations);
  }

  /// The data points of the last fit (camera frame), for tests and drawing.
  [[nodiscard]] std::span<const Eigen::Vector3d> data() const noexcept { return e_.data(); }

  /// The energy's residuals and Jacobian rows at a state (data-to-model rows first, then the
  /// model-to-data rows), with their weights: what the fit minimises, for tests.
  using Linearisation = detail::FitEnergy::Linearisation;
  void linearise(const HandFitStart& at, Linearisation& out) { e_.linearise(at, out); }
  /// The residuals of linearise() recomputed at `at` with the correspondences of `with` kept,
  /// for finite-difference checks of the Jacobian.
  [[nodiscard]] std::vector<double> residuals_with(const HandFitStart& at,
                                                   const HandFitStart& with) {
    return e_.residuals_with(at, with);
  }

 private:
  /// order_ becomes the first `n` entries of the current order_ (all of coarse_ when n is
  /// its size) by energy, the lowest first; failed fits last, a stable order keeps the first
  /// of equals. The order is sorted, not the fits: stable_sort's buffer comes from plain new,
  /// which need not align a fit's Eigen members as AVX wants.
  void rank_coarse(std::size_t n) {
    if (n == coarse_.size()) {
      order_.resize(coarse_.size());
      for (std::size_t k = 0; k < order_.size(); ++k)
        order_[k] = k;
    } else {
      order_.resize(n);
    }
    std::stable_sort(order_.begin(), order_.end(), [&](std::size_t i, std::size_t j) {
      return coarse_[i].ok() && (!coarse_[j].ok() || coarse_[i].energy < coarse_[j].energy);
    });
  }

  /// The damped Gauss-Newton step from the accepted state's normal equations.
  /// With `rigid`, only the rotation, translation and scale move (the angles held).
  [[nodiscard]] FitVector step(double damping, bool rigid) const {
    Eigen::Matrix<double, fit_param_count, fit_param_count> A = H_accepted_;
    FitVector g = g_accepted_;
    for (int k = 0; k < fit_param_count; ++k)
      A(k, k) += damping * H_accepted_(k, k) + 1e-12;
    if (rigid) {
      A.bottomRows<dof_count>().setZero();
      A.rightCols<dof_count>().setZero();
      A.bottomRightCorner<dof_count, dof_count>().setIdentity();
      g.tail<dof_count>().setZero();
    }
    return A.ldlt().solve(-g);
  }

  /// The state moved by `delta`: the rotation on the left, the scale and angles projected
  /// into their bounds.
  void apply(const FitVector& delta, Eigen::Matrix3d& R, Eigen::Vector3d& t, double& s,
             HandPose& pose) const {
    const Eigen::Vector3d w = delta.segment<3>(0);
    if (w.norm() > 0.0)
      R = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix() * R;
    t += delta.segment<3>(3);
    s = std::clamp(s + delta(6), params().min_scale, params().max_scale);
    for (int d = 0; d < dof_count; ++d)
      pose.angles[static_cast<std::size_t>(d)] += delta(7 + d);
    pose = e_.model().valid(pose);
  }

  /// Levenberg-Marquardt from `start`: a step that lowers the energy (with the temporal
  /// prior) is taken and the damping eased; one that does not is refused and the damping
  /// raised. The correspondences are those of the state each energy is measured at.
  /// `damping_io`: where the damping starts (params().damping when null), and where it ended.
  HandFit fit_gathered(const HandFitStart& start, const HandFit* previous, int iterations,
                       bool rigid = false, double* damping_io = nullptr) {
    HandFit best;
    best.handedness = e_.model().handedness();
    if (e_.data().size() < std::min(params().min_points, params().max_points))
      return best;
    // A start that is no rigid pose (not finite, not a rotation) determines nothing.
    const Eigen::Matrix3d& R0 = start.T_camera_hand.linear();
    if (!start.T_camera_hand.matrix().allFinite() || !std::isfinite(start.scale) ||
        !(R0.transpose() * R0).isIdentity(1e-6) || !(R0.determinant() > 0.0)) {
      best.status = Status::degenerate;
      return best;
    }
    Eigen::Matrix3d R = start.T_camera_hand.linear();
    Eigen::Vector3d t = start.T_camera_hand.translation();
    double s = std::clamp(start.scale, params().min_scale, params().max_scale);
    HandPose pose = e_.model().valid(start.pose);
    const HandFitStart held = previous != nullptr ? previous->start() : HandFitStart{};
    const HandFitStart* prior = previous != nullptr ? &held : nullptr;
    e_.place(pose, R, t, s);
    double energy = e_.normal_equations(prior, rigid);
    double objective = energy + e_.stats().temporal + e_.stats().prior;
    accept(best, energy, 0);
    double damping = damping_io != nullptr ? *damping_io : params().damping;
    for (int it = 1; it <= iterations; ++it) {
      Eigen::Matrix3d R2 = R;
      Eigen::Vector3d t2 = t;
      double s2 = s;
      HandPose pose2 = pose;
      apply(step(damping, rigid), R2, t2, s2, pose2);
      e_.place(pose2, R2, t2, s2);
      const double e2 = e_.normal_equations(prior, rigid);
      if (e2 + e_.stats().temporal + e_.stats().prior < objective) {
        R = R2;
        t = t2;
        s = s2;
        pose = pose2;
        energy = e2;
        objective = e2 + e_.stats().temporal + e_.stats().prior;
        accept(best, energy, it);
        damping = std::max(damping / 3.0, 1e-7);
      } else {
        damping = std::min(damping * 4.0, 1e7);
      }
    }
    if (damping_io != nullptr)
      *damping_io = damping;
    return best;
  }

  /// The current state becomes the accepted one: its normal equations are where the next
  /// step starts, and it is the best fit so far.
  void accept(HandFit& out, double energy, int iteration) {
    H_accepted_ = e_.H();
    g_accepted_ = e_.g();
    keep(out, energy, iteration);
  }

  void keep(HandFit& out, double energy, int iteration) const {
    out.status = Status::ok;
    out.pose = e_.pose();
    out.T_camera_hand.linear() = e_.posed().R;
    out.T_camera_hand.translation() = e_.posed().t;
    out.scale = e_.posed().scale;
    out.residuals = e_.stats();
    out.energy = energy;
    out.iterations = iteration;
    out.keypoints = e_.posed().joints.keypoints();
  }

  detail::FitEnergy e_;
  std::vector<HandFitStart> starts_;
  std::vector<HandFit> coarse_;
  std::vector<std::size_t> order_;  // coarse_ by energy
  std::vector<double> damping_;     // per start of a search: its damping where it paused
  Eigen::Matrix<double, fit_param_count, fit_param_count> H_accepted_;
  FitVector g_accepted_;
};

}  // namespace handpose
