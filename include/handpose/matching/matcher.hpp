// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// PoseMatcher: the paper's matching strategy as a facade over the parts of matching/.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include <handpose/cloud/concept.hpp>
#include <handpose/core/template_set.hpp>
#include <handpose/matching/clusters.hpp>
#include <handpose/matching/follow.hpp>
#include <handpose/matching/grasp.hpp>
#include <handpose/matching/hand_fit.hpp>
#include <handpose/matching/label_hysteresis.hpp>
#include <handpose/matching/params.hpp>
#include <handpose/matching/result.hpp>
#include <handpose/matching/scorer.hpp>
#include <handpose/matching/search.hpp>
#include <handpose/matching/track.hpp>
#include <handpose/segmentation/common.hpp>

namespace handpose {

/// The paper's matching strategy (section 3.4) as a state machine, with a tracking module.
///
/// Gestures (Algorithm 2): on the first frame every gesture template is registered onto the
/// hand cluster by stochastic ICP; afterwards every template starts from the best template's
/// previous pose (all share the hand frame), predicted by constant velocity, and runs standard
/// ICP; the best score wins, with hysteresis. Grasping (Algorithm 3): with two clusters the
/// object templates are registered onto both by stochastic ICP and the best fit names the
/// object; the approach templates go onto the other cluster; both are tracked by ICP while
/// apart; when their clusters merge the interaction templates are registered (around the
/// hand's last pose) and then tracked. A track whose score, fitness or motion is implausible
/// is lost and re-initialised, first around its last good pose, then by a full search.
///
/// The algorithm is picked once, at construction (MatchMode), with the settings that differ
/// between the two.
class PoseMatcher {
 public:
  /// @throws std::invalid_argument for invalid parameters, an empty set, a named template
  ///         that is missing, or no gesture template
  explicit PoseMatcher(TemplateSet templates, MatcherParams params = {})
      : set_(std::move(templates)),
        p_((params.validate(), std::move(params))),
        grasping_(p_.mode == MatchMode::grasping ||
                  (p_.mode == MatchMode::automatic && !set_.of_kind(TemplateKind::object).empty())),
        scorer_(set_, p_.scoring),
        left_set_(mirrored(set_)),
        left_scorer_(left_set_, p_.scoring),
        clusters_(p_.clusters),
        follow_(follow_params(p_, grasping_)),
        recheck_(recheck_params(p_, grasping_)),
        tracker_(make_tracker()),
        fit_(p_.fit, gesture_names(), p_.num_threads),
        report_fitted_(report_fitted()),
        named_fingers_(named_fingers()),
        probe_order_(pick(p_.gestures, TemplateKind::gesture)) {}

  [[nodiscard]] const TemplateSet& templates() const noexcept { return set_; }
  [[nodiscard]] const MatcherParams& params() const noexcept { return p_; }
  [[nodiscard]] bool grasping() const noexcept { return grasping_; }

  /// The camera image the next clouds come from, for the fitted hand
  /// (FitStageParams::view); nullopt: none known.
  /// @throws std::invalid_argument for an invalid view (FitView::validate)
  void set_view(const std::optional<FitView>& view) { fit_.set_view(view); }

  /// The templates a left hand's track registers (where the fitted hand is a left one). By
  /// default the set mirrored (mirrored()): a template seen from the hand's side then shows
  /// the mirrored hand's other side. Templates rendered of a left hand from the same views
  /// (synth::TemplateParams::handedness) show the side the camera sees.
  /// @throws std::invalid_argument unless `left` holds the set's templates (the same names
  ///         and kinds in the same order); the templates in use are then kept
  void set_left_templates(TemplateSet left) {
    if (left.size() != set_.size())
      throw std::invalid_argument(
          "PoseMatcher::set_left_templates: " + std::to_string(left.size()) +
          " templates, the set has " + std::to_string(set_.size()));
    for (std::size_t i = 0; i < set_.size(); ++i) {
      const Template& a = set_.templates[i];
      const Template& b = left.templates[i];
      if (a.name != b.name || a.kind != b.kind)
        throw std::invalid_argument("PoseMatcher::set_left_templates: template " +
                                    std::to_string(i) + " is \"" + b.name + "\", the set's \"" +
                                    a.name + "\" (same names and kinds, same order)");
    }
    // The scorer refers to the set's templates, whose buffer the moves below keep.
    TemplateScorer scorer(left, p_.scoring);
    if (!grasping_ && p_.scoring.shared_box)
      scorer.share_box(pick(p_.gestures, TemplateKind::gesture));
    left_set_ = std::move(left);
    left_scorer_ = std::move(scorer);
  }

  /// Forgets every track: the next frame searches afresh.
  void reset() {
    std::visit([](auto& t) { t.reset(); }, tracker_);
    fit_.reset();
    near_.clear();
    last_fingers_.reset();
    last_tpl_ = std::numeric_limits<std::size_t>::max();
    probe_turn_ = sibling_turn_ = 0;
    hand_side_ = Handedness::right;
    frame_ = 0;
    quiet_until_ = 0;
  }

  /// One frame, taken at time `stamp_s` [s] (the sensor's clock; later frames, later
  /// stamps): the clusters of cloud[indices] (Clustering labels, one per entry of `indices`;
  /// indices empty = the whole cloud). Fills `out` (its timings are the caller's).
  /// `background_removed` false: nothing (no wall, no table) was taken from behind the
  /// clusters, so a cluster wider than crop_extent may be a person with the hand held before
  /// them, and a new hand search takes its fronts (see ClusterParams::crop_extent).
  /// @throws std::invalid_argument for a stamp that is not finite
  template <point_cloud Cloud>
  void update(const Cloud& cloud, std::span<const std::uint32_t> indices, const Clustering& c,
              FrameResult& out, double stamp_s, bool background_removed = true) {
    if (!std::isfinite(stamp_s))
      throw std::invalid_argument("PoseMatcher::update: stamp_s must be finite");
    out.frame = frame_;
    out.tracks.clear();
    out.state = TrackState::empty;
    clusters_.gather(cloud, indices, c, !background_removed && p_.clusters.crop_extent > 0.0);
    out.cluster_count = clusters_.cluster_count();
    if (frame_ < quiet_until_) {  // a search found no hand a moment ago: not every frame
      ++frame_;
      return;
    }
    const Searcher search(p_.search, {frame_, p_.seed, p_.num_threads, grasping_}, side_scorer(),
                          clusters_, icp_workspace_);
    const LossTest loss(p_.loss, !grasping_, set_);
    Follower follower(follow_, p_.label, recheck_, clusters_, search, loss, stamp_s, scores_,
                      tracking_templates());
    MatchFrame frame{side_set(), clusters_, search, loss, follower, follow_.predict, stamp_s};
    std::visit([&](auto& t) { t.update(frame, out); }, tracker_);
    fit_hand(cloud, indices, c, out);
    remember_near(out);
    follow_handedness(out, stamp_s);
    ++frame_;
  }

  /// One frame of a sensor running at `frame_rate` (30 Hz), frames 1 / 30 s apart: update at
  /// next_stamp().
  template <point_cloud Cloud>
  void update(const Cloud& cloud, std::span<const std::uint32_t> indices, const Clustering& c,
              FrameResult& out, bool background_removed = true) {
    update(cloud, indices, c, out, next_stamp(), background_removed);
  }

  /// [s] the next frame's stamp for a sensor at `frame_rate`: frames since the start (or the
  /// last reset) / frame_rate.
  [[nodiscard]] double next_stamp() const noexcept {
    return static_cast<double>(frame_) / frame_rate;
  }

  /// [Hz] the frame rate update() without a stamp assumes (Kinect v1)
  static constexpr double frame_rate = 30.0;

 private:
  using Tracker = std::variant<GestureTracker, GraspTracker>;

  // Confirming searches and the recheck are for gestures: in a grasping scene touch and
  // occlusion move the scores anyway.
  [[nodiscard]] static FollowParams follow_params(const MatcherParams& p, bool grasping) {
    FollowParams f = p.follow;
    if (grasping)
      f.confirm_searches = 0;
    return f;
  }
  [[nodiscard]] static RecheckParams recheck_params(const MatcherParams& p, bool grasping) {
    RecheckParams r = p.recheck;
    r.enabled = r.enabled && !grasping;
    return r;
  }

  // The hand track fitted (FitStageParams), except while it holds the object: the hand's
  // cluster is then the object's too. A grasp's hand keeps its template's name. For
  // gestures, a search whose fit finds no hand (HandFitStage::explains_hand) leaves no track.
  template <point_cloud Cloud>
  void fit_hand(const Cloud& cloud, std::span<const std::uint32_t> indices, const Clustering& c,
                FrameResult& out) {
    if (!p_.fit.enabled)
      return;
    if (out.state == TrackState::interaction) {
      fit_.reset();
      return;
    }
    if (fit_.update(cloud, indices, c, clusters_, out, out.state == TrackState::searching,
                    report_fitted_) ||
        grasping_)
      return;
    // No hand: no track; the scene is searched again retry_frames later.
    std::visit([](auto& t) { t.reset(); }, tracker_);
    out.tracks.clear();
    out.state = TrackState::empty;
    quiet_until_ = frame_ + 1 + p_.fit.retry_frames;
  }

  // The templates are a right hand's; a left hand is matched against them mirrored
  // (mirrored()). Where the fitted hand is the other hand than the templates the hand track
  // registers, they change hands and the track starts again at the fitted hand's pose.
  void follow_handedness(const FrameResult& out, double stamp_s) {
    const Track* hand = out.track("hand");
    if (hand == nullptr || !hand->hand || hand->hand->fit.handedness == hand_side_)
      return;
    hand_side_ = hand->hand->fit.handedness;
    std::visit([&](auto& t) { t.reseat_hand(hand->hand->fit.T_camera_hand, stamp_s); }, tracker_);
  }
  [[nodiscard]] const TemplateSet& side_set() const noexcept {
    return hand_side_ == Handedness::right ? set_ : left_set_;
  }
  [[nodiscard]] const TemplateScorer& side_scorer() const noexcept {
    return hand_side_ == Handedness::right ? scorer_ : left_scorer_;
  }

  // The templates a running hand track registers (FitStageParams::templates_by_fit): its own
  // and, where the fit names the track, the carried fit's gesture's. Where the templates name
  // it: every template on a frame whose carried finger states differ from the last frame's
  // (the hand changed its pose); else those that scored near the best on the last frame
  // (near_), those whose named pose reads as the carried fingers where the track's own
  // template does not, and one more in turn each frame (next_probe: every other frame a
  // sibling of the track's template, else a gesture), so that the template of a pose the fit
  // has not followed yet still gets registered, and once it fits, stays in.
  [[nodiscard]] TrackingTemplates tracking_templates() {
    tracking_also_.clear();
    if (!p_.fit.templates_by_fit || grasping_)
      return {};
    if (report_fitted_) {
      const std::string* g = fit_.carried_gesture();
      if (g == nullptr)
        return {};
      if (const Template* t = set_.find(*g))
        tracking_also_.push_back(static_cast<std::size_t>(t - set_.templates.data()));
      return {false, tracking_also_};
    }
    const FingerStates* f = fit_.carried_fingers();
    const bool changed = !(last_fingers_ && f != nullptr && *last_fingers_ == *f);
    last_fingers_ = f != nullptr ? std::optional(*f) : std::nullopt;
    if (changed || near_.size() != set_.size() || probe_order_.empty())
      return {};
    // Fingers that read as the track's own template's add nothing that template does not show.
    const bool other_fingers =
        !(last_tpl_ < set_.size() && named_fingers_[last_tpl_] && *named_fingers_[last_tpl_] == *f);
    const std::size_t probe = next_probe(*f, other_fingers);
    for (std::size_t i = 0; i < set_.size(); ++i) {
      if ((other_fingers && named_fingers_[i] && *named_fingers_[i] == *f) || near_[i] != 0 ||
          i == probe)
        tracking_also_.push_back(i);
    }
    return {false, tracking_also_};
  }

  // This frame's probe. Where the fingers read as the track's template, every other frame
  // probes in turn one of the other templates that read so too (siblings_: the fit cannot
  // tell them from the track's, so only their shapes can); else one gesture in turn.
  [[nodiscard]] std::size_t next_probe(const FingerStates& f, bool other_fingers) {
    siblings_.clear();
    for (std::size_t i = 0; i < set_.size() && !other_fingers; ++i) {
      if (i != last_tpl_ && named_fingers_[i] && *named_fingers_[i] == f)
        siblings_.push_back(i);
    }
    if (!siblings_.empty() && frame_ % 2 == 0)
      return siblings_[sibling_turn_++ % siblings_.size()];
    return probe_order_[probe_turn_++ % probe_order_.size()];
  }

  // Marks the templates whose score this frame lies within the recheck's ratio of the hand
  // track's best (RecheckParams::ratio): the next frame's subset keeps them.
  void remember_near(const FrameResult& out) {
    near_.assign(set_.size(), 0);
    last_tpl_ = set_.size();
    const Track* hand = out.track("hand");
    if (hand == nullptr)
      return;
    if (const Template* t = set_.find(hand->matched_template))
      last_tpl_ = static_cast<std::size_t>(t - set_.templates.data());
    double best = std::numeric_limits<double>::infinity();
    for (const Candidate& c : hand->candidates)
      best = std::min(best, c.score);
    for (const Candidate& c : hand->candidates) {
      if (!std::isfinite(c.score) || c.score > p_.recheck.ratio * best)
        continue;
      if (const Template* t = set_.find(c.template_name))
        near_[static_cast<std::size_t>(t - set_.templates.data())] = 1;
    }
  }

  // Per template, the finger states of its named pose (none for an object, an interaction
  // or a name HandPose does not know).
  [[nodiscard]] std::vector<std::optional<FingerStates>> named_fingers() const {
    const HandModel model;
    const auto& known = HandPose::names();
    std::vector<std::optional<FingerStates>> out;
    for (const Template& t : set_.templates) {
      const bool named = t.kind == TemplateKind::gesture &&
                         std::find(known.begin(), known.end(), t.name) != known.end();
      out.push_back(named ? std::optional(finger_states(model, HandPose::named(t.name)))
                          : std::nullopt);
    }
    return out;
  }

  // Whether the fitted gesture names the hand track: for gestures (Algorithm 2), when asked,
  // and when the finger states can name every gesture matched (gesture_rules(); a set with
  // poses they cannot tell apart, such as the approach poses, keeps the templates' names).
  [[nodiscard]] bool report_fitted() const {
    if (grasping_ || p_.fit.label != LabelSource::fitted)
      return false;
    const auto names = gesture_names();
    return std::all_of(names.begin(), names.end(),
                       [](const std::string& n) { return has_gesture_rule(n); });
  }

  // The names of the gesture templates matched (MatcherParams::gestures, or all).
  [[nodiscard]] std::vector<std::string> gesture_names() const {
    std::vector<std::string> out;
    for (const std::size_t i : pick(p_.gestures, TemplateKind::gesture))
      out.push_back(set_.templates[i].name);
    return out;
  }

  // The template indices of `names` (all of `kind` when empty).
  [[nodiscard]] std::vector<std::size_t> pick(const std::vector<std::string>& names,
                                              TemplateKind kind) const {
    std::vector<std::size_t> out;
    if (names.empty()) {
      for (std::size_t i = 0; i < set_.templates.size(); ++i) {
        if (set_.templates[i].kind == kind)
          out.push_back(i);
      }
    }
    for (const auto& n : names) {
      const Template& t = set_.at(n);  // throws for a missing name
      if (t.kind != kind)
        throw std::invalid_argument("MatcherParams: \"" + n + "\" is an " + kind_name(t.kind) +
                                    " template, not a " + kind_name(kind) + " one");
      out.push_back(static_cast<std::size_t>(&t - set_.templates.data()));
    }
    return out;
  }

  // The strategy, picked once: the gesture tracker, or the grasp tracker with its templates.
  [[nodiscard]] Tracker make_tracker() {
    if (set_.size() == 0)
      throw std::invalid_argument("PoseMatcher: the template set is empty");
    auto gestures = pick(p_.gestures, TemplateKind::gesture);
    if (gestures.empty())
      throw std::invalid_argument("PoseMatcher: no gesture template to match");
    if (!grasping_) {
      if (p_.scoring.shared_box) {
        scorer_.share_box(gestures);
        left_scorer_.share_box(gestures);
      }
      return GestureTracker(std::move(gestures));
    }
    std::vector<std::string> present;
    for (const auto& n : p_.approach) {
      if (set_.find(n) != nullptr)
        present.push_back(n);
    }
    auto approach = present.empty() ? gestures : pick(present, TemplateKind::gesture);
    return GraspTracker(p_.grasp, p_.search.contact_track.max_correspondence_distance,
                        std::move(approach), pick({}, TemplateKind::object),
                        pick({}, TemplateKind::interaction));
  }

  TemplateSet set_;
  MatcherParams p_;
  bool grasping_ = false;
  TemplateScorer scorer_;
  TemplateSet left_set_;                      // set_ mirrored: a left hand's templates
  TemplateScorer left_scorer_;                // ... prepared
  Handedness hand_side_ = Handedness::right;  // the templates the hand track registers
  FrameClusters clusters_;
  FollowParams follow_;    // p_.follow, as the algorithm runs it
  RecheckParams recheck_;  // p_.recheck, as the algorithm runs it
  Tracker tracker_;
  HandFitStage fit_;
  bool report_fitted_ = false;                              // report_fitted()
  std::vector<std::optional<FingerStates>> named_fingers_;  // named_fingers()
  std::vector<std::size_t> probe_order_;                    // the gesture templates, probed in turn
  std::vector<std::uint8_t> near_;            // per template: near the best last frame
  std::optional<FingerStates> last_fingers_;  // tracking_templates()' carried fingers last frame
  // The hand track's template last frame (none: past the set).
  std::size_t last_tpl_ = std::numeric_limits<std::size_t>::max();
  std::vector<std::size_t> tracking_also_;         // tracking_templates()' list, reused
  std::vector<std::size_t> siblings_;              // next_probe()'s list, reused
  std::size_t probe_turn_ = 0, sibling_turn_ = 0;  // next_probe()'s turns
  std::vector<double> scores_;                     // the label hysteresis' buffer
  IcpWorkspace icp_workspace_;                     // the tracking ICP's
  int frame_ = 0;
  int quiet_until_ = 0;  // no search before this frame (FitStageParams::retry_frames)
};

}  // namespace handpose
