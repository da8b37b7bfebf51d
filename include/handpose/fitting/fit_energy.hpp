// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

// The energy the articulated fit minimises, at one placement of the hand: the data it was
// gathered from, the correspondences (each data point to its nearest part, each visible model
// sample to its nearest data point), the residuals with their analytic Jacobian rows, and the
// normal equations with the priors. HandFitter (hand_fitter.hpp) moves the placement.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <optional>
#include <span>
#include <stdexcept>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <handpose/cloud/concept.hpp>
#include <handpose/cloud/eigen.hpp>
#include <handpose/fitting/depth_image.hpp>
#include <handpose/fitting/fit_params.hpp>
#include <handpose/fitting/fit_parts.hpp>
#include <handpose/fitting/hand_search.hpp>
#include <handpose/model/hand_model.hpp>
#include <handpose/search/nn_grid.hpp>

namespace handpose {

/// The fit's terms at its result.
struct HandFitResiduals {
  /// [m] RMS signed distance of the data points used (within `outlier`) to the surface.
  double data_rms = std::numeric_limits<double>::infinity();
  /// [m] RMS distance of the visible model samples' nearest data points to the surface.
  double model_rms = std::numeric_limits<double>::infinity();
  double inlier_share = 0.0;  ///< share of the data points within `outlier` of the model
  double coverage = 0.0;      ///< share of the visible model samples with data within `covered`
  /// Share of the visible forearm samples with data within `covered` (1 when none is
  /// visible: without a view the forearm is not sampled).
  double arm_coverage = 1.0;
  double temporal = 0.0;          ///< the temporal prior's energy (0 from a fresh start)
  double prior = 0.0;             ///< the joint-coupling prior's energy
  std::size_t data_points = 0;    ///< data points used
  std::size_t model_samples = 0;  ///< visible model samples
};

namespace detail {

/// The fit's energy and its scratch (not API: HandFitter's inside). After the first frames it
/// allocates nothing.
class FitEnergy {
 public:
  FitEnergy(HandModel model, HandFitParams params) : model_(std::move(model)), p_(params) {
    p_.validate();
  }

  [[nodiscard]] const HandModel& model() const noexcept { return model_; }
  [[nodiscard]] const HandFitParams& params() const noexcept { return p_; }
  void set_view(std::optional<FitView> view) {
    if (view)
      view->validate();
    view_ = view;
    if (depth_ && !is_views(*depth_))
      depth_.reset();  // the depth was another image's
  }
  [[nodiscard]] const std::optional<FitView>& view() const noexcept { return view_; }
  /// The frame's depth (HandFitter::set_depth), or none.
  /// @throws std::invalid_argument for an image without a view or of another size than it
  void set_depth(const std::optional<DepthImage>& depth) {
    if (depth && !is_views(*depth))
      throw std::invalid_argument("HandFitter::set_depth: the image must be the view's size");
    depth_ = depth;
  }
  /// Whether `depth` is of the view's size (false without a view).
  [[nodiscard]] bool is_views(const DepthImage& depth) const noexcept {
    return view_ && depth.width() == view_->width && depth.height() == view_->height;
  }
  [[nodiscard]] std::span<const Eigen::Vector3d> data() const noexcept { return data_; }
  [[nodiscard]] const PosedHand& posed() const noexcept { return posed_; }
  [[nodiscard]] const HandPose& pose() const noexcept { return pose_; }
  [[nodiscard]] const HandFitResiduals& stats() const noexcept { return stats_; }
  [[nodiscard]] const Eigen::Matrix<double, fit_param_count, fit_param_count>& H() const noexcept {
    return H_;
  }
  [[nodiscard]] const FitVector& g() const noexcept { return g_; }

  /// A data point and the part it is measured against; `model` marks a model sample's pair.
  struct Correspondence {
    std::size_t point = 0, part = 0;
    bool model = false;
    Eigen::Vector3d local = Eigen::Vector3d::Zero();  ///< a model sample's part coordinates
    /// A data point's contact with its part, at the placement the pair was made at (a model
    /// sample's: its point on the part there, the anchor).
    detail::PartContact contact;
    /// [m] a model sample's data: its nearest data point, or for the forearm the frame's own
    /// point on its line of sight where that is nearer (seen_at).
    Eigen::Vector3d target = Eigen::Vector3d::Zero();
    /// A hand's sample off its silhouette in the frame's depth (background_spacings).
    bool background = false;
  };

  /// The finite points of `cloud` at `indices` (every point when empty), every k-th up to
  /// max_points, become the data; their spacing is measured.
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
    ids_.resize(data_.size());
    for (std::size_t i = 0; i < ids_.size(); ++i)
      ids_[i] = static_cast<std::uint32_t>(i);
    grid_.build(data_, ids_);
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
      // The distance to a part is at least the distance to its sphere (first told from the
      // squares, with a margin that leaves every doubtful case to the exact test).
      const detail::FitPart& part = posed_.parts[k];
      const double reach = part.bound + best.second.distance;
      const double d2 = (q - part.centre).squaredNorm();
      if (reach > 0.0 && d2 > reach * reach * (1.0 + 1e-9))
        continue;
      if (std::sqrt(d2) - part.bound >= best.second.distance)
        continue;
      const detail::PartContact c = detail::contact(part, posed_, q);
      if (c.distance < best.second.distance)
        best = {k, c};
    }
    return best;
  }

  /// The model surface the camera sees, sampled: points of every part on the side facing
  /// the camera and not hidden by another part, into samples_. The forearm only with a view
  /// and inside it: where the arm leaves the data is not known otherwise. The hand's parts
  /// outside the view too: a hand is in the image, and no data lies beyond its border.
  void sample_visible_model() {
    samples_.clear();
    for (std::size_t k = 0; k < posed_.parts.size(); ++k) {
      const detail::FitPart& c = posed_.parts[k];
      if (c.forearm && !view_)
        continue;
      const auto add = [&](const Eigen::Vector3d& local) {
        const Eigen::Vector3d m = detail::part_point(c, posed_, local);
        if ((!c.forearm || view_->sees(m)) && !detail::occluded(posed_, k, m))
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
        const double towards_camera = detail::capsule_angle(c, u, Eigen::Vector3d::Zero());
        for (const double turn : {0.0, flank, -flank})
          add(detail::capsule_local(u, towards_camera + turn));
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
        pairs_.push_back(Correspondence{i, part, false, Eigen::Vector3d::Zero(), c});
    }
    sample_visible_model();
    for (const Sample& s : samples_) {
      const std::size_t near = nearest_data(s.at);
      Eigen::Vector3d target = data_[near];
      const std::optional<Eigen::Vector3d> seen = seen_at(s.at);
      bool background = false;
      if (posed_.parts[s.part].forearm) {
        if (seen && seen->z() < s.at.z() - p_.hidden)
          continue;  // hidden by a surface in front: the camera cannot see it
        if (seen && (*seen - s.at).squaredNorm() < (target - s.at).squaredNorm())
          target = *seen;
      } else {
        background = depth_ && (!seen || seen->z() > s.at.z() + p_.hidden);
      }
      detail::PartContact at;
      at.anchor = s.at;
      pairs_.push_back(Correspondence{near, s.part, true, s.local, at, target, background});
    }
  }

  /// The point the frame's depth (set_depth) holds on the line of sight through model point
  /// `m` [m, camera frame], or none (no depth set, or none measured there): a forearm's
  /// sample is measured against it too, so an arm that runs on outside the hand's cluster (to
  /// the body) is data, and a surface in front of the sample hides it.
  [[nodiscard]] std::optional<Eigen::Vector3d> seen_at(const Eigen::Vector3d& m) const {
    if (!depth_ || !(m.z() > 0.0))
      return std::nullopt;
    const FitView& v = *view_;
    const double u = std::round(v.fx * m.x() / m.z() + v.cx);
    const double w = std::round(v.fy * m.y() / m.z() + v.cy);
    const auto in_image = [](double x, int size) { return x >= 0.0 && x < size; };
    if (!in_image(u, v.width) || !in_image(w, v.height))
      return std::nullopt;  // no pixel (and no int of a projection far outside)
    const double z = depth_->at(static_cast<int>(u), static_cast<int>(w));
    if (!std::isfinite(z))
      return std::nullopt;
    return Eigen::Vector3d((u - v.cx) * z / v.fx, (w - v.cy) * z / v.fy, z);
  }

  /// The data point nearest to `m`: through the grid, or by a scan when the grid declines
  /// (a point far off the data).
  [[nodiscard]] std::size_t nearest_data(const Eigen::Vector3d& m) const {
    const Eigen::Vector3d l = m - grid_.origin();
    const NnGrid::Query q{static_cast<float>(l.x()), static_cast<float>(l.y()),
                          static_cast<float>(l.z())};
    float best_d2 = std::numeric_limits<float>::infinity();
    NnGrid::Point best{0.0f, 0.0f, 0.0f, 0};
    if (grid_.nearest_within(q, best_d2, best) == NnGrid::Outcome::found && std::isfinite(best_d2))
      return best.id;
    std::size_t nearest = 0;
    double d2 = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < data_.size(); ++i) {
      const double e = (data_[i] - m).squaredNorm();
      if (e < d2) {
        d2 = e;
        nearest = i;
      }
    }
    return nearest;
  }

  /// A correspondence's residual at the current placement, and its Jacobian row into `J`
  /// (when given): a data point's signed distance to its part (residual()), or a model
  /// sample's distance to its data point beyond sample_spacings data spacings (off the hand's
  /// silhouette, background_spacings), the sample moving with its part (the forearm's within
  /// arm_slack more counting nothing). `moved`: the placement is not the one the pair was
  /// made at (a data point's contact is found again). `rigid`: the row's global columns only.
  double linear_residual(const Correspondence& c, FitJacobianRow* J, bool moved = false,
                         bool rigid = false) const {
    const detail::FitPart& part = posed_.parts[c.part];
    const Eigen::Vector3d& d = c.model ? c.target : data_[c.point];
    if (!c.model) {
      // The pair's own contact, unless the hand moved since it was made.
      const detail::PartContact contact = moved ? detail::contact(part, posed_, d) : c.contact;
      const double r = residual(part, contact.distance);
      if (J != nullptr && r == 0.0)
        J->setZero();
      else if (J != nullptr)
        detail::distance_jacobian(posed_, part, contact, *J, true, !rigid);
      return r;
    }
    detail::PartContact contact;
    contact.anchor = moved ? detail::part_point(part, posed_, c.local) : c.contact.anchor;
    const Eigen::Vector3d gap = d - contact.anchor;
    const double n = gap.norm();
    contact.normal = n > 1e-12 ? Eigen::Vector3d(gap / n) : Eigen::Vector3d::UnitZ();
    // Within the data's own spacing a sample has data: the gap is measured beyond it.
    const double spacings = c.background ? p_.background_spacings : p_.sample_spacings;
    const double r = std::max(0.0, n - spacings * spacing_ - (part.forearm ? p_.arm_slack : 0.0));
    if (J != nullptr && r == 0.0)
      J->setZero();
    else if (J != nullptr)
      detail::distance_jacobian(posed_, part, contact, *J, false, !rigid);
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

  /// Each correspondence's residual, weight and Jacobian row (with `rigid`, its global
  /// columns only), handed to `take`; also counts what the residuals report (into stats_).
  template <class Take>
  void accumulate(Take&& take, bool rigid = false) {
    correspond();
    std::size_t n_data = 0, n_model = 0;
    for (const Correspondence& c : pairs_)
      ++(c.model ? n_model : n_data);
    stats_ = {};
    stats_.data_points = n_data;
    stats_.model_samples = n_model;
    double sum_data = 0.0, sum_model = 0.0;
    std::size_t covered = 0, arm_samples = 0, arm_covered = 0;
    FitJacobianRow J;
    for (const Correspondence& c : pairs_) {
      const double r = linear_residual(c, &J, false, rigid);
      if (c.model) {
        const bool near = std::abs(r) < p_.covered;
        covered += near ? 1 : 0;
        if (posed_.parts[c.part].forearm) {
          ++arm_samples;
          arm_covered += near ? 1 : 0;
        }
        sum_model += r * r;
        take(r, p_.model_weight * huber_weight(r, p_.model_huber) / static_cast<double>(n_model), J,
             posed_.parts[c.part].bone);
      } else {
        sum_data += r * r;
        take(r, huber_weight(r, p_.huber) / static_cast<double>(n_data), J,
             posed_.parts[c.part].bone);
      }
    }
    if (n_data > 0)
      stats_.data_rms = std::sqrt(sum_data / static_cast<double>(n_data));
    if (n_model > 0) {
      stats_.model_rms = std::sqrt(sum_model / static_cast<double>(n_model));
      stats_.coverage = static_cast<double>(covered) / static_cast<double>(n_model);
    }
    if (arm_samples > 0)
      stats_.arm_coverage = static_cast<double>(arm_covered) / static_cast<double>(arm_samples);
    stats_.inlier_share =
        data_.empty() ? 0.0 : static_cast<double>(n_data) / static_cast<double>(data_.size());
  }

  /// Builds the normal equations at the current placement; returns the data terms' energy.
  /// H() is symmetric. With `rigid`, only its global block (rotation, translation, scale) and
  /// g()'s are summed from the residuals, all a rigid step reads (HandFitter::step); the
  /// energy and the residuals' statistics are the same either way.
  double normal_equations(const HandFitStart* previous, bool rigid = false) {
    H_.setZero();
    g_.setZero();
    double energy = 0.0;
    // A row is zero but for the 7 global columns and its bone's DoFs: only those are summed,
    // in ascending order, into the lower triangle (the solver's LDLT reads no other).
    std::array<int, 7 + 7> cols{0, 1, 2, 3, 4, 5, 6};
    const auto take = [&](double r, double w, const FitJacobianRow& J, int bone) {
      if (r == 0.0)
        return;  // a row of zeros (linear_residual) adds nothing
      const BoneDofs dofs = rigid ? BoneDofs{} : bone_dofs(bone);
      const int n = 7 + dofs.count;
      for (int k = 0; k < dofs.count; ++k)
        cols[static_cast<std::size_t>(7 + k)] =
            7 + static_cast<int>(dofs.dofs[static_cast<std::size_t>(k)]);
      for (int a = 0; a < n; ++a) {
        const int i = cols[static_cast<std::size_t>(a)];
        const double wj = w * J(i);
        g_(i) += (w * r) * J(i);
        for (int b = 0; b <= a; ++b) {
          const int j = cols[static_cast<std::size_t>(b)];
          H_(i, j) += wj * J(j);
        }
      }
      energy += w * r * r;
    };
    accumulate(take, rigid);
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
    for (int j = 1; j < fit_param_count; ++j)  // the upper triangle mirrors the lower
      for (int i = 0; i < j; ++i)
        H_(i, j) = H_(j, i);
    return energy;
  }

  /// The energy's residuals and Jacobian rows at a state (data-to-model rows first, then the
  /// model-to-data rows), with their weights: what the fit minimises, for tests.
  struct Linearisation {
    std::vector<double> residuals, weights;
    std::vector<FitJacobianRow> rows;
  };
  void linearise(const HandFitStart& at, Linearisation& out) {
    place(at.pose, at.T_camera_hand.linear(), at.T_camera_hand.translation(), at.scale);
    out = {};
    const auto take = [&out](double r, double w, const FitJacobianRow& J, int) {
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
      r.push_back(linear_residual(c, nullptr, true));
    return r;
  }

  struct Sample {
    Eigen::Vector3d at;
    std::size_t part = 0;
    Eigen::Vector3d local;  ///< part coordinates (detail::part_point)
  };

 private:
  HandModel model_;
  HandFitParams p_;
  std::optional<FitView> view_;
  std::optional<DepthImage> depth_;  ///< the frame's depth, the view's size
  std::vector<Eigen::Vector3d> data_;
  double spacing_ = 0.0;  ///< [m] the median distance of a data point to its nearest
  std::vector<double> spacings_;
  NnGrid grid_;  ///< over data_, for the model samples' nearest points
  std::vector<std::uint32_t> ids_;
  std::vector<Sample> samples_;
  std::vector<Correspondence> pairs_;
  PosedHand posed_;
  HandPose pose_;
  HandFitResiduals stats_;
  Eigen::Matrix<double, fit_param_count, fit_param_count> H_;
  FitVector g_;
};

}  // namespace detail
}  // namespace handpose
