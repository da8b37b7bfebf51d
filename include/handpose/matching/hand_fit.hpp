// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// The fitted hand inside matching: the hand track's points fitted by HandFitter, searched
// from the candidate templates' poses when the track starts, tracked frame to frame after,
// and its gesture read from the finger states.

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <handpose/cloud/concept.hpp>
#include <handpose/detail/math.hpp>
#include <handpose/detail/parallel.hpp>
#include <handpose/fitting/depth_image.hpp>
#include <handpose/fitting/finger_states.hpp>
#include <handpose/fitting/hand_fitter.hpp>
#include <handpose/fitting/hand_search.hpp>
#include <handpose/matching/clusters.hpp>
#include <handpose/matching/result.hpp>
#include <handpose/segmentation/common.hpp>

namespace handpose {

/// Which label Track::template_name reports for a gesture track (Algorithm 2).
enum class LabelSource : std::uint8_t {
  fitted,    ///< the fitted hand's gesture (finger states), the template's where no fit is
  template_  ///< the best template's, as the paper has it
};

/// The hands the fit tries on a new track: the one that explains the points better is kept
/// (a left hand is the mirrored model) until the track is searched again.
enum class FitHands : std::uint8_t { right, left, both };

/// Parameters of the fit inside matching (HandFitStage).
struct FitStageParams {
  bool enabled = true;  ///< false: no fit; tracks report their templates only
  FitHands hands = FitHands::both;
  LabelSource label = LabelSource::fitted;
  HandFitParams fit{};  ///< the fit itself (HandFitter)
  /// The camera image the clouds come from, when known: the forearm is then asked to have
  /// data inside it, and which end the arm enters from is known (FitView).
  std::optional<FitView> view;
  /// A tracked fit whose data RMS passes this times the track's running level has slid off
  /// the hand: the hand is searched for again.
  double refit_ratio = 1.6;
  double level_rate = 0.1;  ///< the running level's weight of one frame
  /// A new fitted gesture is reported once it has been read this many frames in a row (the
  /// first frame of a track reports its reading at once).
  int label_frames = 2;
  /// A searched fit is a hand (HandFitStage::explains_hand) when it explains at least this
  /// share of its points (within HandFitParams::outlier): a hand explains nearly all of its
  /// cluster; a body, a desk or a wall leaves a third of it or more unexplained.
  double min_inlier_share = 0.9;
  /// A hand tracked whose fit slid off is searched for again as the same hand: a track's hand
  /// does not change sides (a hard frame's search can pick the other); a new track tries both.
  bool keep_hand = true;
  /// The frames after a search of both hands on which the fit also searches the other hand
  /// than the one it carries: the track's hand is the one of the lower energy summed over the
  /// search and these frames (one noisy frame's search can pick the wrong hand). 0 = the
  /// search alone decides.
  int side_frames = 2;
  /// [rad] / [m] a tracked fit whose rigid pose lies this far from the best template's is
  /// also started from the template's pose (the lower energy wins); 0.785 rad = 45 deg
  double template_angle = 0.785;
  double template_distance = 0.03;
  /// Frames after a search that found no hand before a new track is searched for.
  int retry_frames = 15;
  /// A gesture track's tracking frame registers by ICP only its template and, where the
  /// fitted gesture names the track (LabelSource::fitted), the fitted gesture's; where the
  /// templates name it, those near the best on the last frame, those whose named pose reads as
  /// the carried fit's finger states where the track's template does not, and one more in turn
  /// (PoseMatcher). So its cost does not grow with the gestures matched; searches,
  /// confirmations, rechecks, a frame that fits worse than the track's level and one whose
  /// carried finger states changed run them all. false: every template on every frame, as the
  /// paper has it.
  bool templates_by_fit = true;

  /// @throws std::invalid_argument naming the field out of its domain
  void validate() const {
    fit.validate();
    if (view)
      view->validate();
    if (!(refit_ratio >= 1.0) || !std::isfinite(refit_ratio))
      throw std::invalid_argument("FitStageParams: refit_ratio must be >= 1 and finite");
    if (!(level_rate > 0.0 && level_rate <= 1.0))
      throw std::invalid_argument("FitStageParams: level_rate must be in (0, 1]");
    if (label_frames < 1)
      throw std::invalid_argument("FitStageParams: label_frames must be >= 1");
    if (!(min_inlier_share >= 0.0 && min_inlier_share <= 1.0))
      throw std::invalid_argument("FitStageParams: min_inlier_share must be in [0, 1]");
    if (!(template_angle > 0.0) || !(template_distance > 0.0))
      throw std::invalid_argument(
          "FitStageParams: template_angle and template_distance must be > 0");
    if (retry_frames < 0 || side_frames < 0)
      throw std::invalid_argument("FitStageParams: retry_frames and side_frames must be >= 0");
  }
};

/// The hand track's fit from frame to frame. Its fitters hold their scratch: a tracked frame
/// allocates nothing once the buffers have grown.
class HandFitStage {
 public:
  /// `gestures`: the names the fitted finger states may be read as (gesture_of);
  /// `num_threads`: the hands of a search are fitted in parallel (0 = all cores), with the
  /// same results for every count.
  /// @throws std::invalid_argument for invalid parameters (FitStageParams::validate)
  HandFitStage(FitStageParams params, std::vector<std::string> gestures, int num_threads = 1)
      : p_((params.validate(), std::move(params))),
        gestures_(std::move(gestures)),
        num_threads_(num_threads) {
    for (const auto h : {Handedness::right, Handedness::left}) {
      if (p_.hands == FitHands::both || (p_.hands == FitHands::right) == (h == Handedness::right))
        fitters_.emplace_back(HandModel({}, JointLimits::standard(), h), p_.fit);
    }
    for (auto& f : fitters_)
      f.set_view(p_.view);
    reach_ = hand_reach(fitters_.front().model(), p_.fit.max_scale);
  }

  /// Forgets the fitted hand: the next fit searches.
  void reset() {
    last_.reset();
    level_ = 0.0;
    side_left_ = 0;
    label_.clear();
    pending_.clear();
    pending_frames_ = 0;
  }

  /// Fits the hand track of `out` (role "hand"), if any, to its points: on a front of a wider
  /// cluster (ClusterParams::crop_extent) the front's; else its cluster's (labels of `c`, one
  /// per entry of `indices`; empty indices: the whole cloud), the noise within the hand's
  /// reach of its centre (hand_reach) and the clusters wholly within it. `fresh`: the track was
  /// (re)started this frame by a search, so the fit searches too. `report_fitted`: the fitted
  /// gesture names the track. Returns false when a search found no hand there
  /// (explains_hand): the fit is then forgotten, and the caller drops the track.
  template <point_cloud Cloud>
  bool update(const Cloud& cloud, std::span<const std::uint32_t> indices, const Clustering& c,
              const FrameClusters& clusters, FrameResult& out, bool fresh, bool report_fitted) {
    Track* hand = nullptr;
    for (auto& t : out.tracks) {
      if (t.role == "hand")
        hand = &t;
    }
    if (hand == nullptr || hand->cluster < 0) {
      if (out.state != TrackState::lost)
        reset();  // no hand, or it coasts: the next one is searched for
      return true;
    }
    if (const ClusterCloud* front = front_of(clusters, *hand))
      points_.assign(front->points.begin(), front->points.end());
    else
      gather(cloud, indices, c, hand->cluster);
    // The frame's depth is the caller's cloud, read in place: not kept past this frame.
    look_at_depth(&cloud);
    const struct Forget {
      HandFitStage& s;
      ~Forget() { s.look_at_depth<Cloud>(nullptr); }
    } forget{*this};
    searched_ = false;
    HandFit fit = fresh || !last_ ? search(*hand) : confirm_side(*hand, follow(*hand));
    if (!fit.ok()) {
      reset();
      return true;
    }
    if (searched_ && !explains_hand(fit)) {
      reset();
      return false;
    }
    const HandFitter& fitter = fitter_of(fit.handedness);
    FittedHand fh;
    fh.fingers = finger_states(fitter.model(), fit.pose);
    fh.gesture = smoothed_label(gesture_of(fh.fingers, gestures_), fresh || !last_);
    fh.fit = fit;
    fingers_ = fh.fingers;
    last_ = std::move(fit);
    hand->hand = std::move(fh);
    if (report_fitted)
      hand->template_name = hand->hand->gesture;
    return true;
  }

  /// Whether a fit found a hand: it explains its points (min_inlier_share).
  [[nodiscard]] bool explains_hand(const HandFit& fit) const {
    return fit.ok() && fit.residuals.inlier_share >= p_.min_inlier_share;
  }

  [[nodiscard]] const FitStageParams& params() const noexcept { return p_; }

  /// The gesture the carried fit reports (after the hysteresis), or null when no fit is
  /// carried: the next frame's fit searches.
  [[nodiscard]] const std::string* carried_gesture() const noexcept {
    return last_ ? &label_ : nullptr;
  }

  /// The carried fit's finger states, or null when no fit is carried.
  [[nodiscard]] const FingerStates* carried_fingers() const noexcept {
    return last_ ? &fingers_ : nullptr;
  }

  /// The camera image the next clouds come from (FitStageParams::view), or none.
  /// @throws std::invalid_argument for an invalid view (FitView::validate)
  void set_view(const std::optional<FitView>& view) {
    if (view)
      view->validate();
    p_.view = view;
    for (auto& f : fitters_)
      f.set_view(view);
  }

 private:
  // The frame's depth to every fitter where the cloud is the view's image (DepthImage::of),
  // none for a null cloud: the forearm's samples are tested against it.
  template <point_cloud Cloud>
  void look_at_depth(const Cloud* cloud) {
    const std::optional<DepthImage> image =
        cloud != nullptr && p_.view ? DepthImage::of(*cloud, *p_.view) : std::nullopt;
    for (auto& f : fitters_)
      f.set_depth(image);
  }

  // The front of a wider cluster the hand track is on (of its fronts, the nearest to its
  // pose), or null when it is on a whole cluster.
  [[nodiscard]] static const ClusterCloud* front_of(const FrameClusters& clusters,
                                                    const Track& hand) {
    const ClusterCloud* best = nullptr;
    const Eigen::Vector3d at = hand.T_camera_model.translation();
    for (std::size_t k = 0; k < clusters.size(); ++k) {
      const ClusterCloud& cc = clusters[k];
      if (cc.id == hand.cluster && cc.front &&
          (best == nullptr || (cc.centroid - at).norm() < (best->centroid - at).norm()))
        best = &cc;
    }
    return best;
  }

  // The cluster's points, the noise within the hand's reach of its centre, and every other
  // cluster that lies wholly within that reach: clustering splits a thin finger off at a depth
  // gap, but a body or a wall reaches beyond the hand.
  template <point_cloud Cloud>
  void gather(const Cloud& cloud, std::span<const std::uint32_t> indices, const Clustering& c,
              int cluster) {
    const auto point = [&](std::size_t i) {
      return point3d(cloud, indices.empty() ? i : static_cast<std::size_t>(indices[i]));
    };
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    std::size_t n = 0;
    for (std::size_t i = 0; i < c.labels.size(); ++i) {
      if (c.labels[i] == cluster) {
        centre += point(i);
        ++n;
      }
    }
    centre /= static_cast<double>(std::max<std::size_t>(n, 1));
    within_.assign(static_cast<std::size_t>(std::max(c.cluster_count, 0)), 1);
    for (std::size_t i = 0; i < c.labels.size(); ++i) {
      const std::int32_t l = c.labels[i];
      if (l >= 0 && static_cast<std::size_t>(l) < within_.size() &&
          (point(i) - centre).norm() >= reach_)
        within_[static_cast<std::size_t>(l)] = 0;
    }
    points_.clear();
    for (std::size_t i = 0; i < c.labels.size(); ++i) {
      const std::int32_t l = c.labels[i];
      const bool near = l < 0 ? (point(i) - centre).norm() < reach_
                              : static_cast<std::size_t>(l) < within_.size() &&
                                    within_[static_cast<std::size_t>(l)] != 0;
      if (l == cluster || near)
        points_.push_back(point(i).template cast<float>());
    }
  }

  // Every hand (or `only` that one) searched; the lowest energy wins and sets the track's
  // level. A search of both hands starts the count of each hand's energy (side_frames).
  HandFit search(const Track& hand, std::optional<Handedness> only = std::nullopt) {
    searched_ = true;
    HandFit best = search_hands(hand, only);
    level_ = best.ok() ? best.residuals.data_rms : 0.0;
    if (!only && fitters_.size() == 2) {
      side_energy_ = searched_energy_;
      side_left_ = p_.side_frames;
    }
    return best;
  }

  // On the frames after a search of both hands, the other hand than `fit`'s is searched too
  // and each hand's energy added to its sum; the hand of the lower sum is the track's.
  HandFit confirm_side(const Track& hand, HandFit fit) {
    if (side_left_ <= 0 || !fit.ok() || searched_)
      return fit;
    --side_left_;
    const Handedness other =
        fit.handedness == Handedness::right ? Handedness::left : Handedness::right;
    HandFit g = search_hands(hand, other);
    side_energy_[side(fit.handedness)] += fit.energy;
    side_energy_[side(other)] += g.ok() ? g.energy : inf;
    if (!explains_hand(g) || !(side_energy_[side(other)] < side_energy_[side(fit.handedness)]))
      return fit;
    level_ = g.residuals.data_rms;
    return g;
  }
  [[nodiscard]] static std::size_t side(Handedness h) noexcept {
    return h == Handedness::right ? 0 : 1;
  }

  // Every hand (or `only` that one) searched from the named poses of the track's candidates,
  // placed by shape and at the templates' rigid poses; the lowest energy wins.
  HandFit search_hands(const Track& hand, std::optional<Handedness> only) {
    poses_.clear();
    starts_.clear();
    const auto& known = HandPose::names();
    for (const Candidate& cand : hand.candidates) {
      if (std::find(known.begin(), known.end(), cand.template_name) == known.end())
        continue;
      poses_.push_back(HandPose::named(cand.template_name));
      starts_.push_back({poses_.back(), cand.T_camera_model, 1.0});
    }
    if (poses_.empty())
      poses_.push_back(HandPose::named("palm"));
    // The hands in parallel: each fitter has its own scratch and reads the shared starts.
    found_.assign(fitters_.size(), HandFit{});
    errors_.assign(fitters_.size(), nullptr);
    detail::for_each_block(fitters_.size(), 1, num_threads_,
                           [&](std::size_t h, std::size_t, std::size_t) {
                             if (only && fitters_[h].model().handedness() != *only)
                               return;
                             try {
                               found_[h] = fitters_[h].search(points_, {}, poses_, starts_);
                             } catch (...) {
                               errors_[h] = std::current_exception();
                             }
                           });
    for (const auto& e : errors_) {
      if (e)
        std::rethrow_exception(e);
    }
    HandFit best;
    searched_energy_.fill(inf);
    for (std::size_t h = 0; h < found_.size(); ++h) {
      HandFit& f = found_[h];
      if (only && fitters_[h].model().handedness() != *only)
        continue;  // not searched
      if (f.ok())
        searched_energy_[side(fitters_[h].model().handedness())] = f.energy;
      if (f.ok() && (!best.ok() || f.energy < best.energy))
        best = std::move(f);
      else if (!best.ok() && !f.ok())
        best.status = f.status;
    }
    return best;
  }

  // The last fit carried on; one that slid off the hand (its data RMS well above the track's
  // level) is searched for again, as the same hand (FitStageParams::keep_hand). Where the best
  // template tells another story (template_start), the fit also starts from it, and the lower
  // energy wins: a finger that curls on a gesture change can stop half way, at a fit that
  // explains the points as well.
  HandFit follow(const Track& hand) {
    HandFitter& fitter = fitter_of(last_->handedness);
    HandFit f = fitter.track(points_, {}, *last_);
    if (!f.ok() || f.residuals.data_rms > p_.refit_ratio * level_)
      return search(hand, p_.keep_hand ? std::optional(last_->handedness) : std::nullopt);
    if (const auto start = template_start(fitter.model(), hand, f)) {
      HandFit g = fitter.fit(points_, {}, *start);
      if (g.ok() && g.energy < f.energy)
        f = std::move(g);
    }
    level_ += p_.level_rate * (f.residuals.data_rms - level_);
    return f;
  }

  // The best template's named pose at the fit's scale where the template tells another
  // story than the fit: at the template's own rigid pose where the two lie apart
  // (FitStageParams::template_angle, template_distance: a fit turned palm for back explains a
  // flat hand's points nearly as well), else at the fit's where its finger states read as
  // another gesture.
  [[nodiscard]] std::optional<HandFitStart> template_start(const HandModel& model,
                                                           const Track& hand,
                                                           const HandFit& fit) const {
    const auto& known = HandPose::names();
    if (std::find(known.begin(), known.end(), hand.matched_template) == known.end())
      return std::nullopt;
    const Eigen::Isometry3d& T = hand.T_camera_model;
    const bool apart =
        detail::rotation_angle(fit.T_camera_hand.linear().transpose() * T.linear()) >
            p_.template_angle ||
        (fit.T_camera_hand.translation() - T.translation()).norm() > p_.template_distance;
    HandFitStart s{HandPose::named(hand.matched_template), apart ? T : fit.T_camera_hand,
                   fit.scale};
    if (!apart && finger_states(model, s.pose) == finger_states(model, fit.pose))
      return std::nullopt;
    return s;
  }

  // The reported gesture: a new reading replaces it after label_frames frames in a row.
  std::string smoothed_label(std::string reading, bool fresh) {
    if (fresh || label_.empty() || reading == label_) {
      label_ = std::move(reading);
      pending_.clear();
      pending_frames_ = 0;
      return label_;
    }
    pending_frames_ = reading == pending_ ? pending_frames_ + 1 : 1;
    pending_ = std::move(reading);
    if (pending_frames_ >= p_.label_frames) {
      label_ = pending_;
      pending_.clear();
      pending_frames_ = 0;
    }
    return label_;
  }

  [[nodiscard]] HandFitter& fitter_of(Handedness h) {
    for (auto& f : fitters_) {
      if (f.model().handedness() == h)
        return f;
    }
    return fitters_.front();
  }

  FitStageParams p_;
  std::vector<std::string> gestures_;
  int num_threads_ = 1;
  std::vector<HandFitter> fitters_;
  std::vector<HandFit> found_;              // a search's fit of each hand
  std::vector<std::exception_ptr> errors_;  // ... or what it threw
  double reach_ = 0.0;
  std::vector<Eigen::Vector3f> points_;  // the hand's points this frame [m], camera frame
  std::vector<std::uint8_t> within_;     // per cluster id: wholly within the hand's reach
  std::vector<HandPose> poses_;
  std::vector<HandFitStart> starts_;
  std::optional<HandFit> last_;
  FingerStates fingers_;  // last_'s
  double level_ = 0.0;    // [m] the running data RMS of the track's fits
  std::string label_, pending_;
  int pending_frames_ = 0;
  bool searched_ = false;  // this frame's fit came from a search
  // Per hand (right, left): the last search's energy [m^2]; the sum since the last search of
  // both (confirm_side); the frames left that add to it.
  std::array<double, 2> searched_energy_{};
  std::array<double, 2> side_energy_{};
  int side_left_ = 0;
  static constexpr double inf = std::numeric_limits<double>::infinity();
};

}  // namespace handpose
