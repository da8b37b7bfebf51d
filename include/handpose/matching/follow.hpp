// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// One tracked thing from frame to frame: associate it with a cluster, track it by ICP, test
// it for loss, re-initialise it; or find it by a full search.

#include <algorithm>
#include <cmath>
#include <optional>
#include <span>
#include <stdexcept>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <handpose/matching/clusters.hpp>
#include <handpose/matching/label_hysteresis.hpp>
#include <handpose/matching/result.hpp>
#include <handpose/matching/search.hpp>
#include <handpose/matching/track.hpp>

namespace handpose {

/// How a track is followed (Follower).
struct FollowParams {
  bool predict = true;  ///< constant velocity on SE(3) before ICP
  /// [m] a prediction that moves a track farther than this in one frame is checked against
  /// ICP from the track's last pose (a sliding fit accelerates itself); infinity = never.
  double second_start_step = 0.02;
  /// Gesture tracks (Algorithm 2) only: a track a full search found is searched for again on
  /// each of this many frames after (each frame draws other restarts), and the better fit
  /// kept; one search's pick, far from the camera or in heavy noise, is sometimes a hand
  /// turned upside down. 0 = never.
  int confirm_searches = 2;
  /// On a loss, first a stochastic search around the last good pose (then the full search).
  bool local_reinit = true;
  int coast_frames = 3;  ///< frames a track with no cluster coasts on its prediction
  /// [m] a track none of whose clusters holds its template takes the nearest cluster within
  /// this (plus its farthest move, LossParams::max_speed, since it was seen)
  double association_reach = 0.15;

  /// @throws std::invalid_argument naming the field out of its domain
  void validate() const {
    if (!(second_start_step > 0.0))
      throw std::invalid_argument("FollowParams: second_start_step must be > 0");
    if (confirm_searches < 0 || coast_frames < 0)
      throw std::invalid_argument("FollowParams: confirm_searches and coast_frames must be >= 0");
    if (!(association_reach >= 0.0) || !std::isfinite(association_reach))
      throw std::invalid_argument("FollowParams: association_reach must be >= 0 and finite");
  }
};

/// The templates a running track's frame registers by ICP (FitStageParams::templates_by_fit).
struct TrackingTemplates {
  bool all = true;  ///< every template of the track; false: its reported one and `also`
  std::span<const std::size_t> also;  ///< template indices (those the fitted hand reads as)
};

/// The track of `role` that reports template `pick` of the candidates `cs` on cluster id
/// `cluster_id`.
[[nodiscard]] inline Track make_track(const char* role, const CandidateSet& cs, std::size_t pick,
                                      int cluster_id) {
  const Candidate& c = cs.fits[pick];
  Track t;
  t.role = role;
  t.template_name = c.template_name;
  t.matched_template = c.template_name;
  t.T_camera_model = c.T_camera_model;
  t.rmse = c.rmse;
  t.score = c.score;
  t.fitness = c.fitness;
  t.candidates = cs.fits;
  t.cluster = cluster_id;
  return t;
}

/// Follows one tracked thing through the frame whose clusters and searches it is given.
class Follower {
 public:
  /// The frame's clusters, searches and loss test; its time stamp `stamp_s` [s]; `scratch`
  /// the label's buffer, kept from frame to frame; `tracking` the templates a running
  /// track's ICP registers (searches and rechecks run them all).
  Follower(const FollowParams& follow, const LabelParams& label, const RecheckParams& recheck,
           FrameClusters& clusters, const Searcher& search, const LossTest& loss, double stamp_s,
           std::vector<double>& scratch, TrackingTemplates tracking = {})
      : p_(follow),
        label_(label),
        recheck_(recheck),
        clusters_(clusters),
        search_(search),
        loss_(loss),
        stamp_s_(stamp_s),
        scores_(scratch),
        tracking_(tracking) {}

  /// [s] the frame's time stamp
  [[nodiscard]] double stamp_s() const noexcept { return stamp_s_; }

  /// Tracks (or finds) the thing of memory m with the templates `tpls` (indices into the
  /// set), appends its track as `role` to `out`, and returns the state reached. `avoid`: a
  /// cluster index not to use (-1: none).
  TrackState follow(TrackMemory& m, std::span<const std::size_t> tpls, const char* role,
                    FrameResult& out, int avoid = -1) {
    if (m.active) {
      if (const auto state = step(m, tpls, role, out, avoid))
        return *state;
      m = {};  // fall back to the full search
    }
    return start(m, tpls, role, out, avoid);
  }

 private:
  // A running track's frame; nullopt: it is lost for good.
  std::optional<TrackState> step(TrackMemory& m, std::span<const std::size_t> tpls,
                                 const char* role, FrameResult& out, int avoid) {
    const Eigen::Isometry3d pred = m.predicted(p_.predict);
    const int k = associate(m, pred, avoid);
    if (k < 0) {
      ++m.missing;
      return m.missing <= p_.coast_frames ? std::optional(TrackState::lost) : std::nullopt;
    }
    CandidateSet cs = track_from(m, pred, tpls, k);
    if (loss_.believable(cs.best_fit(), m, pred, stamp_s_ - m.seen_s)) {
      keep_healthy(m, tpls, k, cs, role, out);
      return TrackState::tracking;
    }
    // Lost: re-initialise around the last good pose, on the same cluster.
    if (p_.local_reinit) {
      CandidateSet ls = search_.search_all_around(tpls, k, m.T);
      if (loss_.believable(ls.best_fit())) {
        m.remember(tpls[ls.best], ls.best_fit().T_camera_model, false, stamp_s_);
        report(ls, ls.best, k, role, out);
        return TrackState::searching;
      }
    }
    return std::nullopt;
  }

  // The cluster that holds the track's template at its prediction, else the nearest.
  [[nodiscard]] int associate(const TrackMemory& m, const Eigen::Isometry3d& pred,
                              int avoid) const {
    const PreparedTemplate& pt = search_.scorer()[m.tpl];
    const int k = clusters_.holding(pt.cloud, pred, avoid);
    if (k >= 0)
      return k;
    const double reach = p_.association_reach + loss_.params().max_speed * (stamp_s_ - m.seen_s);
    return clusters_.nearest(pred * pt.centroid, reach, avoid);
  }

  // ICP of the frame's templates from the prediction; of every template, as without the fit,
  // when those fit worse than the track's level (RecheckParams::ratio: a gesture changing).
  [[nodiscard]] CandidateSet track_from(const TrackMemory& m, const Eigen::Isometry3d& pred,
                                        std::span<const std::size_t> tpls, int k) const {
    const auto some = [&](std::size_t t) {
      return tracking_.all || t == m.tpl ||
             std::find(tracking_.also.begin(), tracking_.also.end(), t) != tracking_.also.end();
    };
    CandidateSet cs = track_each(m, pred, tpls, k, some);
    if (!tracking_.all && m.level > 0.0 && !(cs.best_fit().score <= recheck_.ratio * m.level))
      cs = track_each(m, pred, tpls, k, [](std::size_t) { return true; });
    return cs;
  }

  // A fit that slides (along a forearm, say) gains speed, which a constant-velocity start
  // carries on, so a fast prediction also starts from the last pose, and the better fit wins.
  template <class Pick>
  [[nodiscard]] CandidateSet track_each(const TrackMemory& m, const Eigen::Isometry3d& pred,
                                        std::span<const std::size_t> tpls, int k,
                                        Pick&& run) const {
    CandidateSet cs = search_.track_some(tpls, k, pred, run);
    if ((pred.translation() - m.T.translation()).norm() > p_.second_start_step)
      cs.keep_better(search_.track_some(tpls, k, m.T, run));
    return cs;
  }

  // A believable track's frame: confirmed by another full search while it is young,
  // rechecked when it fits worse than it did, and its label smoothed.
  void keep_healthy(TrackMemory& m, std::span<const std::size_t> tpls, int k, CandidateSet& cs,
                    const char* role, FrameResult& out) {
    if (m.confirm > 0) {
      const int left = --m.confirm;
      CandidateSet fs = search_.search_all(tpls, k);
      if (fs.best_fit().score < cs.best_fit().score) {
        m.remember(tpls[fs.best], fs.best_fit().T_camera_model, false, stamp_s_);
        m.confirm = left;
        report(fs, fs.best, k, role, out);
        return;
      }
    }
    if (recheck(recheck_, m, tpls, k, search_, cs, stamp_s_)) {
      report(cs, cs.best, k, role, out);
      return;
    }
    // The pose is the best fit's (all templates share the model frame); the label is smoothed.
    const std::size_t pick = smoothed(m, cs, tpls);
    m.remember(tpls[pick], cs.best_fit().T_camera_model, true, stamp_s_);
    report(cs, pick, k, role, out);
    out.tracks.back().T_camera_model = cs.best_fit().T_camera_model;
  }

  // A new track by the full search on the cluster a hand search starts on; a front of a wider
  // cluster: its other fronts are searched too, and the better fit kept.
  TrackState start(TrackMemory& m, std::span<const std::size_t> tpls, const char* role,
                   FrameResult& out, int avoid) {
    clusters_.add_geodesic_fronts();
    int k = clusters_.search_start(avoid);
    if (k < 0)
      return TrackState::empty;
    CandidateSet cs = search_.search_all(tpls, k);
    const ClusterCloud& first = clusters_.at(k);
    for (std::size_t j = 0; j < clusters_.size() && first.front; ++j) {
      const ClusterCloud& c = clusters_[j];
      if (&c == &first || static_cast<int>(j) == avoid || !c.front || c.id != first.id)
        continue;
      if (cs.keep_better(search_.search_all(tpls, static_cast<int>(j))))
        k = static_cast<int>(j);
    }
    if (!loss_.believable(cs.best_fit()) && loss_.params().enabled) {
      report(cs, cs.best, k, role, out);
      return TrackState::lost;
    }
    m.remember(tpls[cs.best], cs.best_fit().T_camera_model, false, stamp_s_);
    m.confirm = p_.confirm_searches;
    report(cs, cs.best, k, role, out);
    return TrackState::searching;
  }

  // The label to report (LabelHysteresis): a position in `tpls`.
  [[nodiscard]] std::size_t smoothed(TrackMemory& m, const CandidateSet& cs,
                                     std::span<const std::size_t> tpls) {
    if (!label_.enabled || !m.active)
      return cs.best;
    const auto cur = std::find(tpls.begin(), tpls.end(), m.tpl);
    scores_.clear();
    for (const auto& c : cs.fits)
      scores_.push_back(c.score);
    return m.label.update(static_cast<std::size_t>(cur - tpls.begin()), scores_, label_.margin,
                          label_.frames);
  }

  void report(const CandidateSet& cs, std::size_t pick, int k, const char* role,
              FrameResult& out) const {
    out.tracks.push_back(make_track(role, cs, pick, clusters_.at(k).id));
  }

  const FollowParams& p_;
  const LabelParams& label_;
  const RecheckParams& recheck_;
  FrameClusters& clusters_;
  const Searcher& search_;
  const LossTest& loss_;
  double stamp_s_;
  std::vector<double>& scores_;
  TrackingTemplates tracking_;
};

/// What a frame's trackers work with: the set, the frame's clusters, its searches, the loss
/// test and the follower over them.
struct MatchFrame {
  const TemplateSet& set;
  FrameClusters& clusters;
  const Searcher& search;
  const LossTest& loss;
  Follower& follower;
  bool predict;    ///< FollowParams::predict
  double stamp_s;  ///< [s] the frame's time stamp
};

}  // namespace handpose
