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
#include <handpose/fitting/fit_parts.hpp>
#include <handpose/fitting/hand_search.hpp>
#include <handpose/model/hand_model.hpp>

namespace handpose {

/// The fit's terms at its result.
struct HandFitResiduals {
  /// [m] RMS signed distance of the data points used (within `outlier`) to the surface.
  double data_rms = std::numeric_limits<double>::infinity();
  /// [m] RMS distance of the visible model samples' nearest data points to the surface.
  double model_rms = std::numeric_limits<double>::infinity();
  double inlier_share = 0.0;      ///< share of the data points within `outlier` of the model
  double coverage = 0.0;          ///< share of the visible model samples with data within `covered`
  double temporal = 0.0;          ///< the temporal prior's energy (0 from a fresh start)
  double prior = 0.0;             ///< the joint-coupling prior's energy
  std::size_t data_points = 0;    ///< data points used
  std::size_t model_samples = 0;  ///< visible model samples
};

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
      : model_(std::move(model)), p_(params) {
    p_.validate();
  }

  [[nodiscard]] const HandModel& model() const noexcept { return model_; }
  [[nodiscard]] const HandFitParams& params() const noexcept { return p_; }

  /// The camera's image, when the points come from one: model samples outside it are not
  /// asked to have data, and the forearm's are asked to inside it. Without a view (the
  /// default) the forearm has no model-to-data term. Holds until changed.
  /// @throws std::invalid_argument for an invalid view (FitView::validate)
  void set_view(std::optional<FitView> view) {
    if (view)
      view->validate();
    view_ = view;
  }
  [[nodiscard]] const std::optional<FitView>& view() const noexcept { return view_; }

  /// Fits from `start` the points of `cloud` at `indices` (every point when empty).
  /// too_few_points when fewer than min_points are finite.
  template <point_cloud Cloud>
  [[nodiscard]] HandFit fit(const Cloud& cloud, std::span<const std::uint32_t> indices,
                            const HandFitStart& start) {
    gather(cloud, indices);
    return fit_gathered(start, nullptr, p_.iterations);
  }
  /// The best of several starts (the lowest energy; the first of equals).
  template <point_cloud Cloud>
  [[nodiscard]] HandFit fit(const Cloud& cloud, std::span<const std::uint32_t> indices,
                            std::span<const HandFitStart> starts) {
    gather(cloud, indices);
    HandFit best;
    for (const HandFitStart& s : starts) {
      HandFit f = fit_gathered(s, nullptr, p_.iterations);
      if (f.ok() && (!best.ok() || f.energy < best.energy))
        best = f;
      else if (!best.ok() && !f.ok())
        best.status = f.status;
    }
    return best;
  }
  /// Searches for the hand in the points from nothing but their shape: every pose of `poses`
  /// placed by search_starts() (and the `extra` starts, a template's rigid pose for example)
  /// is fitted rigidly (pose, translation, scale) for search_iterations; the best search_keep
  /// are then fitted whole for `iterations`; the best is kept.
  template <point_cloud Cloud>
  [[nodiscard]] HandFit search(const Cloud& cloud, std::span<const std::uint32_t> indices,
                               std::span<const HandPose> poses,
                               std::span<const HandFitStart> extra = {}) {
    gather(cloud, indices);
    search_starts(data_, model_, poses, starts_, arm_exit());
    starts_.insert(starts_.end(), extra.begin(), extra.end());
    coarse_.clear();
    for (const HandFitStart& s : starts_)
      coarse_.push_back(fit_gathered(s, nullptr, p_.search_iterations, true));
    // The lowest energies first; a stable order keeps the first of equals.
    std::stable_sort(coarse_.begin(), coarse_.end(), [](const HandFit& a, const HandFit& b) {
      return a.ok() && (!b.ok() || a.energy < b.energy);
    });
    HandFit best;
    if (!coarse_.empty())
      best.status = coarse_.front().status;
    const int more = p_.iterations;
    for (std::size_t k = 0; k < std::min(p_.search_keep, coarse_.size()); ++k) {
      if (!coarse_[k].ok())
        break;
      HandFit f = fit_gathered(coarse_[k].start(), nullptr, more);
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
    gather(cloud, indices);
    return fit_gathered(previous.start(), &previous, p_.tracking_iterations);
  }

  /// The data points of the last fit (camera frame), for tests and drawing.
  [[nodiscard]] std::span<const Eigen::Vector3d> data() const noexcept { return data_; }

  /// The energy's residuals and Jacobian rows at a state (data-to-model rows first, then the
  /// model-to-data rows), with their weights: what the fit minimises, for tests.
  struct Linearisation {
    std::vector<double> residuals, weights;
    std::vector<FitJacobianRow> rows;
  };
  void linearise(const HandFitStart& at, Linearisation& out) {
    place(at.pose, at.T_camera_hand.linear(), at.T_camera_hand.translation(), at.scale);
    out = {};
    const auto take = [&out](double r, double w, const FitJacobianRow& J) {
      out.residuals.push_back(r);
      out.weights.push_back(w);
      out.rows.push_back(J);
    };
    accumulate(take);
  }
  /// The signed distances the residuals of linearise() are, recomputed at a state with the
  /// correspondences of `with` kept (the parts, and each model sample's data point): for
  /// finite-difference checks of the Jacobian.
  [[nodiscard]] std::vector<double> residuals_with(const HandFitStart& at,
                                                   const HandFitStart& with) {
    place(with.pose, with.T_camera_hand.linear(), with.T_camera_hand.translation(), with.scale);
    correspond();
    const std::vector<Correspondence> pairs = pairs_;
    place(at.pose, at.T_camera_hand.linear(), at.T_camera_hand.translation(), at.scale);
    std::vector<double> r;
    for (const Correspondence& c : pairs)
      r.push_back(linear_residual(c, nullptr));
    return r;
  }

 private:
  /// A data point and the part it is measured against; `model` marks a model sample's pair.
  struct Correspondence {
    std::size_t point = 0, part = 0;
    bool model = false;
    Eigen::Vector3d local = Eigen::Vector3d::Zero();  ///< a model sample's part coordinates
  };

  template <point_cloud Cloud>
  void gather(const Cloud& cloud, std::span<const std::uint32_t> indices) {
    const std::size_t n = indices.empty() ? point_count(cloud) : indices.size();
    std::size_t finite = 0;
    const auto at = [&](std::size_t k) { return indices.empty() ? k : std::size_t{indices[k]}; };
    for (std::size_t k = 0; k < n; ++k)
      finite += is_finite_point(point3d(cloud, at(k))) ? 1 : 0;
    // Every k-th finite point: deterministic and spread over the cluster.
    const std::size_t stride =
        std::max<std::size_t>(1, (finite + p_.max_points - 1) / p_.max_points);
    data_.clear();
    std::size_t seen = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const Eigen::Vector3d q = point3d(cloud, at(k));
      if (!is_finite_point(q))
        continue;
      if (seen++ % stride == 0)
        data_.push_back(q);
    }
    spacing_ = median_spacing();
  }

  /// Where the data meets the view's border (the mean of the points within border_px of
  /// it), when a view is set and at least 3 points do: where the arm comes in.
  [[nodiscard]] std::optional<Eigen::Vector3d> arm_exit() const {
    if (!view_)
      return std::nullopt;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int n = 0;
    const FitView& v = *view_;
    for (const Eigen::Vector3d& p : data_) {
      if (!(p.z() > 0.0))
        continue;
      const double u = v.fx * p.x() / p.z() + v.cx, w = v.fy * p.y() / p.z() + v.cy;
      const double gap = std::min({u, w, v.width - 1 - u, v.height - 1 - w});
      if (gap < p_.border_px) {
        sum += p;
        ++n;
      }
    }
    if (n < 3)
      return std::nullopt;
    return sum / n;
  }

  /// The median over the data points of the distance to the nearest other (0 for fewer than
  /// two points).
  [[nodiscard]] double median_spacing() {
    spacings_.clear();
    for (std::size_t i = 0; i < data_.size(); ++i) {
      double best = std::numeric_limits<double>::infinity();
      for (std::size_t j = 0; j < data_.size(); ++j) {
        if (j != i)
          best = std::min(best, (data_[i] - data_[j]).squaredNorm());
      }
      if (std::isfinite(best))
        spacings_.push_back(best);
    }
    if (spacings_.empty())
      return 0.0;
    const auto mid = spacings_.begin() + static_cast<std::ptrdiff_t>(spacings_.size() / 2);
    std::nth_element(spacings_.begin(), mid, spacings_.end());
    return std::sqrt(*mid);
  }

  void place(const HandPose& pose, const Eigen::Matrix3d& R, const Eigen::Vector3d& t, double s) {
    posed_.place(model_, pose, R, t, s);
    pose_ = model_.valid(pose);
  }

  /// The part nearest to data point i (the least signed distance).
  [[nodiscard]] std::pair<std::size_t, detail::PartContact> nearest_part(
      const Eigen::Vector3d& q) const {
    std::pair<std::size_t, detail::PartContact> best{0, {}};
    for (std::size_t k = 0; k < posed_.parts.size(); ++k) {
      const detail::PartContact c = detail::contact(posed_.parts[k], posed_, q);
      if (c.distance < best.second.distance)
        best = {k, c};
    }
    return best;
  }

  /// The model surface the camera sees, sampled: points of every part on the side facing
  /// the camera, inside the view and not hidden by another part, into samples_. The forearm
  /// only with a view: without one, where the arm leaves the data is not known.
  void sample_visible_model() {
    samples_.clear();
    for (std::size_t k = 0; k < posed_.parts.size(); ++k) {
      const detail::FitPart& c = posed_.parts[k];
      if (c.forearm && !view_)
        continue;
      const auto add = [&](const Eigen::Vector3d& local) {
        const Eigen::Vector3d m = detail::part_point(c, posed_, local);
        if ((!view_ || view_->sees(m)) && !detail::occluded(posed_, k, m))
          samples_.push_back({m, k, local});
      };
      if (c.box) {
        const double side = posed_.R.col(2).dot(-c.a) < 0.0 ? -1.0 : 1.0;
        // The face towards the camera out to near its outline, where a misplaced palm shows.
        for (const double fx : {-0.9, -0.45, 0.0, 0.45, 0.9}) {
          for (const double fy : {-0.9, -0.45, 0.0, 0.45, 0.9})
            add(Eigen::Vector3d(fx * c.half.x(), fy * c.half.y(), side * c.half.z()) /
                posed_.scale);
        }
        continue;
      }
      // Along the capsule: its crest towards the camera and its two flanks, 60 degrees round
      // the axis either side (the outline itself is seen at grazing angles, without data).
      if (!((c.b - c.a).squaredNorm() > 0.0))
        continue;
      static constexpr std::array<double, 3> along{0.25, 0.75, 1.0};
      static constexpr std::array<double, 5> along_arm{0.1, 0.3, 0.5, 0.7, 0.9};
      constexpr double flank = std::numbers::pi / 3;
      for (const double u :
           c.forearm ? std::span<const double>(along_arm) : std::span<const double>(along)) {
        for (const double turn : {0.0, flank, -flank})
          add(detail::capsule_local(c, u, Eigen::Vector3d::Zero(), turn));
      }
    }
  }

  /// Every correspondence of the current placement into pairs_: the data points within
  /// `outlier` of the model, then the visible model samples with their nearest data points.
  void correspond() {
    pairs_.clear();
    for (std::size_t i = 0; i < data_.size(); ++i) {
      const auto [part, c] = nearest_part(data_[i]);
      if (c.distance < p_.outlier)
        pairs_.push_back(Correspondence{i, part, false});
    }
    sample_visible_model();
    for (const Sample& s : samples_) {
      std::size_t best = 0;
      double d2 = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < data_.size(); ++i) {
        const double e = (data_[i] - s.at).squaredNorm();
        if (e < d2) {
          d2 = e;
          best = i;
        }
      }
      pairs_.push_back(Correspondence{best, s.part, true, s.local});
    }
  }

  /// A correspondence's residual at the current placement, and its Jacobian row into `J`
  /// (when given): a data point's signed distance to its part (residual()), or a model
  /// sample's distance to its data point beyond sample_spacings data spacings, the sample moving
  /// with its part (the forearm's within arm_slack more counting nothing).
  double linear_residual(const Correspondence& c, FitJacobianRow* J) const {
    const detail::FitPart& part = posed_.parts[c.part];
    const Eigen::Vector3d& d = data_[c.point];
    if (!c.model) {
      const detail::PartContact contact = detail::contact(part, posed_, d);
      const double r = residual(part, contact.distance);
      if (J != nullptr) {
        detail::distance_jacobian(posed_, part, contact, *J);
        if (r == 0.0)
          J->setZero();
      }
      return r;
    }
    detail::PartContact contact;
    contact.anchor = detail::part_point(part, posed_, c.local);
    const Eigen::Vector3d gap = d - contact.anchor;
    const double n = gap.norm();
    contact.normal = n > 1e-12 ? Eigen::Vector3d(gap / n) : Eigen::Vector3d::UnitZ();
    // Within the data's own spacing a sample has data: the gap is measured beyond it.
    const double r =
        std::max(0.0, n - p_.sample_spacings * spacing_ - (part.forearm ? p_.arm_slack : 0.0));
    if (J != nullptr) {
      detail::distance_jacobian(posed_, part, contact, *J, false);
      if (r == 0.0)
        J->setZero();
    }
    return r;
  }

  /// A point's residual against a part: its signed distance, but up to arm_slack inside the
  /// forearm nothing (an arm is flatter than its capsule, never wider: it is there to take the
  /// arm's points, not to be fitted).
  [[nodiscard]] double residual(const detail::FitPart& part, double distance) const {
    if (!part.forearm || distance >= 0.0)
      return distance;
    return std::min(0.0, distance + p_.arm_slack);
  }

  [[nodiscard]] static double huber_weight(double r, double delta) {
    const double a = std::abs(r);
    return a <= delta ? 1.0 : delta / a;
  }

  /// Each correspondence's residual, weight and Jacobian row, handed to `take`; also counts
  /// what the residuals report (into stats_).
  template <class Take>
  void accumulate(Take&& take) {
    correspond();
    std::size_t n_data = 0, n_model = 0;
    for (const Correspondence& c : pairs_)
      ++(c.model ? n_model : n_data);
    stats_ = {};
    stats_.data_points = n_data;
    stats_.model_samples = n_model;
    double sum_data = 0.0, sum_model = 0.0;
    std::size_t covered = 0;
    FitJacobianRow J;
    for (const Correspondence& c : pairs_) {
      const double r = linear_residual(c, &J);
      if (c.model) {
        covered += std::abs(r) < p_.covered ? 1 : 0;
        sum_model += r * r;
        take(r, p_.model_weight * huber_weight(r, p_.model_huber) / static_cast<double>(n_model),
             J);
      } else {
        sum_data += r * r;
        take(r, huber_weight(r, p_.huber) / static_cast<double>(n_data), J);
      }
    }
    if (n_data > 0)
      stats_.data_rms = std::sqrt(sum_data / static_cast<double>(n_data));
    if (n_model > 0) {
      stats_.model_rms = std::sqrt(sum_model / static_cast<double>(n_model));
      stats_.coverage = static_cast<double>(covered) / static_cast<double>(n_model);
    }
    stats_.inlier_share =
        data_.empty() ? 0.0 : static_cast<double>(n_data) / static_cast<double>(data_.size());
  }

  /// Builds the normal equations at the current placement; returns the data terms' energy.
  double normal_equations(const HandFit* previous) {
    H_.setZero();
    g_.setZero();
    double energy = 0.0;
    const auto take = [&](double r, double w, const FitJacobianRow& J) {
      H_.noalias() += w * J.transpose() * J;
      g_.noalias() += (w * r) * J.transpose();
      energy += w * r * r;
    };
    accumulate(take);
    // Points the model cannot explain count as if at the outlier distance.
    if (!data_.empty())
      energy += (1.0 - stats_.inlier_share) * p_.outlier * p_.outlier;
    stats_.temporal = 0.0;
    stats_.prior = 0.0;
    for (int f = 0; f < 4; ++f) {
      // r = dip - 2/3 pip, its gradient (1 at the DIP, -2/3 at the PIP).
      const int pip = 7 + static_cast<int>(Dof::index_pip) + 4 * f, dip = pip + 1;
      const double r = pose_.angles[static_cast<std::size_t>(dip - 7)] -
                       2.0 / 3.0 * pose_.angles[static_cast<std::size_t>(pip - 7)];
      const double w = p_.dip_coupling;
      H_(dip, dip) += w;
      H_(pip, pip) += w * 4.0 / 9.0;
      H_(dip, pip) -= w * 2.0 / 3.0;
      H_(pip, dip) -= w * 2.0 / 3.0;
      g_(dip) += w * r;
      g_(pip) -= w * 2.0 / 3.0 * r;
      stats_.prior += w * r * r;
    }
    if (previous != nullptr) {
      for (int d = 0; d < dof_count; ++d) {
        const double e = pose_.angles[static_cast<std::size_t>(d)] -
                         previous->pose.angles[static_cast<std::size_t>(d)];
        H_(7 + d, 7 + d) += p_.temporal_angles;
        g_(7 + d) += p_.temporal_angles * e;
        stats_.temporal += p_.temporal_angles * e * e;
      }
      const double e = posed_.scale - previous->scale;
      H_(6, 6) += p_.temporal_scale;
      g_(6) += p_.temporal_scale * e;
      stats_.temporal += p_.temporal_scale * e * e;
    }
    return energy;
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
    s = std::clamp(s + delta(6), p_.min_scale, p_.max_scale);
    for (int d = 0; d < dof_count; ++d)
      pose.angles[static_cast<std::size_t>(d)] += delta(7 + d);
    pose = model_.valid(pose);
  }

  /// Levenberg-Marquardt from `start`: a step that lowers the energy (with the temporal
  /// prior) is taken and the damping eased; one that does not is refused and the damping
  /// raised. The correspondences are those of the state each energy is measured at.
  HandFit fit_gathered(const HandFitStart& start, const HandFit* previous, int iterations,
                       bool rigid = false) {
    HandFit best;
    best.handedness = model_.handedness();
    if (data_.size() < std::min(p_.min_points, p_.max_points))
      return best;
    Eigen::Matrix3d R = start.T_camera_hand.linear();
    Eigen::Vector3d t = start.T_camera_hand.translation();
    double s = std::clamp(start.scale, p_.min_scale, p_.max_scale);
    HandPose pose = model_.valid(start.pose);
    place(pose, R, t, s);
    double energy = normal_equations(previous);
    double objective = energy + stats_.temporal + stats_.prior;
    accept(best, energy, 0);
    double damping = p_.damping;
    for (int it = 1; it <= iterations; ++it) {
      Eigen::Matrix3d R2 = R;
      Eigen::Vector3d t2 = t;
      double s2 = s;
      HandPose pose2 = pose;
      apply(step(damping, rigid), R2, t2, s2, pose2);
      place(pose2, R2, t2, s2);
      const double e2 = normal_equations(previous);
      if (e2 + stats_.temporal + stats_.prior < objective) {
        R = R2;
        t = t2;
        s = s2;
        pose = pose2;
        energy = e2;
        objective = e2 + stats_.temporal + stats_.prior;
        accept(best, energy, it);
        damping = std::max(damping / 3.0, 1e-7);
      } else {
        damping = std::min(damping * 4.0, 1e7);
      }
    }
    return best;
  }

  /// The current state becomes the accepted one: its normal equations are where the next
  /// step starts, and it is the best fit so far.
  void accept(HandFit& out, double energy, int iteration) {
    H_accepted_ = H_;
    g_accepted_ = g_;
    keep(out, energy, iteration);
  }

  void keep(HandFit& out, double energy, int iteration) const {
    out.status = Status::ok;
    out.pose = pose_;
    out.T_camera_hand.linear() = posed_.R;
    out.T_camera_hand.translation() = posed_.t;
    out.scale = posed_.scale;
    out.residuals = stats_;
    out.energy = energy;
    out.iterations = iteration;
    out.keypoints = posed_.joints.keypoints();
  }

  struct Sample {
    Eigen::Vector3d at;
    std::size_t part = 0;
    Eigen::Vector3d local;  ///< part coordinates (detail::part_point)
  };

  HandModel model_;
  HandFitParams p_;
  std::optional<FitView> view_;
  std::vector<Eigen::Vector3d> data_;
  double spacing_ = 0.0;  ///< [m] the median distance of a data point to its nearest
  std::vector<double> spacings_;
  std::vector<Sample> samples_;
  std::vector<Correspondence> pairs_;
  std::vector<HandFitStart> starts_;
  std::vector<HandFit> coarse_;
  detail::PosedHand posed_;
  HandPose pose_;
  HandFitResiduals stats_;
  Eigen::Matrix<double, fit_param_count, fit_param_count> H_, H_accepted_;
  FitVector g_, g_accepted_;
};

}  // namespace handpose
