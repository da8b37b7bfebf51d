// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// The gesture tracker (the paper's Algorithm 2) and the grasp tracker (Algorithm 3).

#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <stdexcept>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <handpose/core/template_set.hpp>
#include <handpose/matching/follow.hpp>
#include <handpose/matching/result.hpp>
#include <handpose/matching/search.hpp>
#include <handpose/matching/track.hpp>

namespace handpose {

/// An active track started afresh at `T` with its template (an inactive one is left).
inline void reseat(TrackMemory& m, const Eigen::Isometry3d& T, double stamp_s) {
  if (m.active)
    m.remember(m.tpl, T, false, stamp_s);
}

/// Algorithm 2: one hand, the gesture templates tracked together (they share the hand frame).
class GestureTracker {
 public:
  explicit GestureTracker(std::vector<std::size_t> gestures) : gestures_(std::move(gestures)) {}

  void reset() { hand_ = {}; }

  /// The hand track started afresh at `T` [camera frame], seen at `stamp_s` [s], with its
  /// template kept: the fitted hand's pose when the templates change hands.
  void reseat_hand(const Eigen::Isometry3d& T, double stamp_s) { reseat(hand_, T, stamp_s); }

  /// The frame's hand track.
  void update(MatchFrame& f, FrameResult& out) {
    if (f.clusters.empty() && !hand_.active) {
      out.state = TrackState::empty;
      return;
    }
    out.state = f.follower.follow(hand_, gestures_, "hand", out);
  }

 private:
  std::vector<std::size_t> gestures_;
  TrackMemory hand_;
};

/// The grasp tracker's own parameters.
struct GraspParams {
  std::size_t max_clusters = 4;  ///< clusters the object and the hand are searched on at start
  int interaction_retry = 5;     ///< frames before a failed interaction search is tried again
  /// [m] a held object's refinement that moves farther than this off its start has left it
  double held_slide = 0.03;

  /// @throws std::invalid_argument naming the field out of its domain
  void validate() const {
    if (max_clusters < 1 || interaction_retry < 0)
      throw std::invalid_argument("GraspParams: max_clusters must be >= 1, interaction_retry >= 0");
    if (!(held_slide > 0.0))
      throw std::invalid_argument("GraspParams: held_slide must be > 0");
  }
};

/// Algorithm 3: the object and the hand. At the start the object templates are searched on
/// the clusters and the best whole fit names the object; the approach templates find the hand
/// on another. Both are tracked while apart; when their clusters merge the interaction
/// templates (hand and object as one) are searched around the hand and then tracked, the
/// object refined from the interaction's pose.
class GraspTracker {
 public:
  /// Template indices into the set: approach poses, objects and interactions.
  /// `missing_distance` [m]: an object template's point with no correspondence counts at this
  /// in its whole score (the tracking ICP's correspondence bound).
  GraspTracker(GraspParams params, double missing_distance, std::vector<std::size_t> approach,
               std::vector<std::size_t> objects, std::vector<std::size_t> interactions)
      : p_(params),
        missing_distance_(missing_distance),
        approach_(std::move(approach)),
        objects_(std::move(objects)),
        interactions_(std::move(interactions)) {}

  void reset() {
    hand_ = {};
    object_ = {};
    interacting_ = false;
    retry_in_ = 0;
  }

  /// As GestureTracker::reseat_hand (the object's track is kept).
  void reseat_hand(const Eigen::Isometry3d& T, double stamp_s) { reseat(hand_, T, stamp_s); }

  /// The frame's hand and object tracks.
  void update(MatchFrame& f, FrameResult& out) {
    if (interacting_ && follow_interaction(f, out))
      return;
    if (f.clusters.empty()) {
      out.state = hand_.active || object_.active ? TrackState::lost : TrackState::empty;
      if (hand_.active)
        ++hand_.missing;
      if (object_.active)
        ++object_.missing;
      return;
    }
    if (merged_and_held(f, out))
      return;
    if (!object_.active) {
      start(f, out);
      return;
    }
    follow_apart(f, out);
  }

 private:
  // The interaction template's track; false (and everything forgotten) when it is lost.
  bool follow_interaction(MatchFrame& f, FrameResult& out) {
    out.state = f.follower.follow(hand_, held_, "hand", out);
    if (out.state == TrackState::tracking || out.state == TrackState::searching) {
      out.state = TrackState::interaction;
      push_held_object(f, out);
      return true;
    }
    interacting_ = false;
    hand_ = {};
    object_ = {};
    out.tracks.clear();
    return false;
  }

  // Both tracks predicted onto one cluster: the interaction templates are searched there
  // around the hand (a failed search is retried every few frames, not every frame).
  bool merged_and_held(MatchFrame& f, FrameResult& out) {
    if (!hand_.active || !object_.active)
      return false;
    const Eigen::Isometry3d ph = hand_.predicted(f.predict), po = object_.predicted(f.predict);
    const auto& scorer = f.search.scorer();
    const int kh = f.clusters.holding(scorer[hand_.tpl].cloud, ph);
    const int ko = f.clusters.holding(scorer[object_.tpl].cloud, po);
    if (kh < 0 || kh != ko)
      return false;
    if (retry_in_ > 0) {
      --retry_in_;
      return false;
    }
    if (interaction_around(f, kh, ph, out))
      return true;
    retry_in_ = p_.interaction_retry;
    return false;
  }

  // Algorithm 3's start: one cluster may be the hand holding the object already; else which
  // cluster is the object, and the hand on another.
  void start(MatchFrame& f, FrameResult& out) {
    if (f.clusters.size() == 1 && interaction(f, 0, out))
      return;
    identify_object(f, out);
    if (!object_.active)
      return;
    // The approach templates on the other clusters (the forearm may be one of them).
    CandidateSet best;
    int best_k = -1;
    for (std::size_t k = 0; k < f.clusters.size() && k < p_.max_clusters; ++k) {
      if (static_cast<int>(k) == object_cluster_)
        continue;
      CandidateSet cs = f.search.search_all(approach_, static_cast<int>(k));
      if (best_k < 0 || cs.best_fit().score < best.best_fit().score) {
        best = std::move(cs);
        best_k = static_cast<int>(k);
      }
    }
    if (best_k >= 0) {
      hand_.remember(approach_[best.best], best.best_fit().T_camera_model, false, f.stamp_s);
      out.tracks.push_back(make_track("hand", best, best.best, f.clusters.at(best_k).id));
    }
    out.state = TrackState::searching;
  }

  // Apart: each tracked on its own. The hand is associated by its own points, so it may share
  // the object's cluster (merged while the interaction does not fit yet); only a new search
  // avoids the object's cluster.
  void follow_apart(MatchFrame& f, FrameResult& out) {
    const std::size_t object_template[] = {object_.tpl};
    const TrackState so = f.follower.follow(object_, object_template, "object", out);
    const int ko = out.tracks.empty() ? -1 : f.clusters.index_of(out.tracks.back().cluster);
    const TrackState sh = f.follower.follow(hand_, approach_, "hand", out, hand_.active ? -1 : ko);
    if (so == TrackState::tracking && sh == TrackState::tracking)
      out.state = TrackState::tracking;
    else if (so == TrackState::empty && sh == TrackState::empty)
      out.state = TrackState::empty;
    else if (so == TrackState::lost || sh == TrackState::lost)
      out.state = TrackState::lost;
    else
      out.state = TrackState::searching;
  }

  // The object templates on the first clusters; the best fit by whole_score names the object.
  void identify_object(MatchFrame& f, FrameResult& out) {
    const auto& scorer = f.search.scorer();
    double best_score = std::numeric_limits<double>::infinity();
    CandidateSet best;
    int best_k = -1;
    std::size_t best_i = 0;
    for (std::size_t k = 0; k < f.clusters.size() && k < p_.max_clusters; ++k) {
      const CandidateSet cs = f.search.search_all(objects_, static_cast<int>(k));
      for (std::size_t i = 0; i < cs.fits.size(); ++i) {
        const double whole =
            scorer.whole_score(objects_[i], f.clusters[k], cs.fits[i], missing_distance_);
        if (whole < best_score) {
          best_score = whole;
          best = cs;
          best_k = static_cast<int>(k);
          best_i = i;
        }
      }
    }
    if (best_k < 0)
      return;
    object_.remember(objects_[best_i], best.fits[best_i].T_camera_model, false, f.stamp_s);
    object_cluster_ = best_k;
    out.tracks.push_back(make_track("object", best, best_i, f.clusters.at(best_k).id));
  }

  // The interaction templates that hold the known object (all when none is known or none
  // holds it).
  [[nodiscard]] std::vector<std::size_t> held_templates(const TemplateSet& set) const {
    std::vector<std::size_t> tpls;
    for (const std::size_t t : interactions_) {
      if (!object_.active || set.templates[t].object == set.templates[object_.tpl].name)
        tpls.push_back(t);
    }
    return tpls.empty() ? interactions_ : tpls;
  }

  // The interaction templates by a full search on cluster k.
  bool interaction(MatchFrame& f, int k, FrameResult& out) {
    const auto tpls = held_templates(f.set);
    return hold(f, k, tpls, f.search.search_all(tpls, k), out);
  }

  // The interaction templates by a search around the hand's pose, and two more starts each:
  // the hand where it is, and where the template would have it around the object's track
  // (the object's own fit is the better one while the hand hides it, or the hand's while it
  // still reaches).
  bool interaction_around(MatchFrame& f, int k, const Eigen::Isometry3d& hand_prior,
                          FrameResult& out) {
    const auto tpls = held_templates(f.set);
    CandidateSet cs = f.search.search_all_around(tpls, k, hand_prior);
    for (std::size_t i = 0; i < tpls.size(); ++i) {
      keep_better(cs.fits[i], f.search.track(tpls[i], k, hand_prior));
      if (object_.active) {
        const Eigen::Isometry3d around =
            object_.predicted(f.predict) * f.set.templates[tpls[i]].T_model_object.inverse();
        keep_better(cs.fits[i], f.search.track(tpls[i], k, around));
      }
    }
    cs.update();
    return hold(f, k, tpls, std::move(cs), out);
  }

  // Takes the interaction's best fit as the hand's track, when it is believable.
  bool hold(MatchFrame& f, int k, std::vector<std::size_t> tpls, CandidateSet cs,
            FrameResult& out) {
    if (cs.empty())
      return false;
    held_ = std::move(tpls);
    if (!f.loss.believable(cs.best_fit()))
      return false;
    out.tracks.clear();
    hand_ = {};
    hand_.remember(held_[cs.best], cs.best_fit().T_camera_model, false, f.stamp_s);
    out.tracks.push_back(make_track("hand", cs, cs.best, f.clusters.at(k).id));
    interacting_ = true;  // the object's memory stays: it is refined from it while held
    out.state = TrackState::interaction;
    push_held_object(f, out);
    return true;
  }

  static void keep_better(Candidate& c, Candidate other) {
    if (other.score < c.score)
      c = std::move(other);
  }

  // The object's track from the interaction template's pose, refined by the object's own
  // template on the same cluster from two starts: that pose, and the object's own track
  // while it has one (tracked before the hand closed on it); the better fit wins.
  void push_held_object(MatchFrame& f, FrameResult& out) {
    const Track* h = out.track("hand");
    if (h == nullptr)
      return;
    const Template& t = f.set.at(h->matched_template);
    Track o;
    o.role = "object";
    o.template_name = t.object;
    o.matched_template = t.object;
    o.T_camera_model = h->T_camera_model * t.T_model_object;
    o.rmse = h->rmse;
    o.score = h->score;
    o.fitness = h->fitness;
    o.cluster = h->cluster;
    const Template* ot = f.set.find(t.object);
    const int k = f.clusters.index_of(h->cluster);
    if (ot != nullptr && k >= 0)
      refine_held(f, static_cast<std::size_t>(ot - f.set.templates.data()), k, o);
    out.tracks.push_back(o);
  }

  void refine_held(MatchFrame& f, std::size_t oi, int k, Track& o) {
    const auto near = [&](const Candidate& r, const Eigen::Isometry3d& start) {
      return (r.T_camera_model.translation() - start.translation()).norm() < p_.held_slide;
    };
    Candidate c = f.search.track(oi, k, o.T_camera_model);
    if (!near(c, o.T_camera_model))
      c = Candidate{};
    const bool own = object_.active && object_.tpl == oi;
    if (own) {
      const Eigen::Isometry3d start = object_.predicted(f.predict);
      const Candidate d = f.search.track(oi, k, start);
      if (near(d, start) && d.score < c.score)
        c = d;
    }
    if (!f.loss.believable(c)) {
      object_ = {};
      return;
    }
    o.T_camera_model = c.T_camera_model;
    o.rmse = c.rmse;
    o.score = c.score;
    o.fitness = c.fitness;
    object_.remember(oi, c.T_camera_model, own, f.stamp_s);
  }

  GraspParams p_;
  double missing_distance_;
  std::vector<std::size_t> approach_, objects_, interactions_;
  std::vector<std::size_t> held_;  // the interaction templates of the object held
  TrackMemory hand_, object_;
  int object_cluster_ = -1;
  bool interacting_ = false;
  int retry_in_ = 0;  // frames before a failed interaction search is tried again
};

}  // namespace handpose
