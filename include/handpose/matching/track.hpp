// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// A track's memory: its motion model, the loss test, and its health (the recheck).

#include <algorithm>
#include <cmath>
#include <span>
#include <stdexcept>
#include <utility>

#include <Eigen/Geometry>
#include <handpose/core/template_set.hpp>
#include <handpose/matching/label_hysteresis.hpp>
#include <handpose/matching/result.hpp>
#include <handpose/matching/search.hpp>

namespace handpose {

/// What a track remembers from frame to frame.
struct TrackMemory {
  bool active = false;
  std::size_t tpl = 0;  ///< the reported template (its index in the set)
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();         ///< the last pose, camera frame
  Eigen::Isometry3d velocity = Eigen::Isometry3d::Identity();  ///< per frame, camera frame
  bool has_velocity = false;
  LabelHysteresis label;  ///< over the positions in the template list the track is run with
  int missing = 0;        ///< frames without a cluster
  double level = 0.0;     ///< [m] running score of the track's fits (0: none yet)
  int worse = 0;          ///< frames in a row above RecheckParams::ratio x level
  Eigen::Isometry3d anchor = Eigen::Isometry3d::Identity();  ///< the last pose at the level
  int confirm = 0;  ///< full searches still to run on a track a full search found
  double seen_s = 0.0;  ///< [s] the time stamp of the frame it was last remembered on

  /// The pose predicted for this frame: constant velocity on SE(3) over the frames missed
  /// (`predict` false: the last pose).
  [[nodiscard]] Eigen::Isometry3d predicted(bool predict) const {
    if (!predict || !has_velocity)
      return T;
    Eigen::Isometry3d v = velocity;
    for (int i = 0; i < missing; ++i)
      v = velocity * v;
    return v * T;
  }

  /// Commits a new pose, seen at time `stamp_s` [s]. `continuing`: the same track moved (its
  /// velocity is updated); otherwise it starts afresh at T (velocity, label, level and
  /// confirmations forgotten).
  void remember(std::size_t template_index, const Eigen::Isometry3d& pose, bool continuing,
                double stamp_s) {
    if (continuing && active) {
      // Spread over missed frames, the step is unknown: the last velocity is kept.
      velocity = missing > 0 ? velocity : Eigen::Isometry3d(pose * T.inverse());
      has_velocity = true;
    } else {
      velocity = Eigen::Isometry3d::Identity();
      has_velocity = false;
      label.reset();
      level = 0.0;
      worse = 0;
      confirm = 0;
    }
    active = true;
    tpl = template_index;
    T = pose;
    missing = 0;
    seen_s = stamp_s;
  }

  /// Replaces the pose by `pose` as a new start, keeping the doubt on the track's level (its
  /// level, the frames worse than it, and its anchor).
  void restart_keeping_level(std::size_t template_index, const Eigen::Isometry3d& pose,
                             double stamp_s) {
    const double kept_level = level;
    const int kept_worse = worse;
    const Eigen::Isometry3d kept_anchor = anchor;
    remember(template_index, pose, false, stamp_s);
    level = kept_level;
    worse = kept_worse;
    anchor = kept_anchor;
  }
};

/// When a fit is no believable track (the loss detector).
struct LossParams {
  bool enabled = true;  ///< false: every finite fit is believable
  /// [m] a fit whose score passes this at `depth` is lost. For gesture templates in
  /// Algorithm 2 the bound follows the Kinect's depth noise, (z / depth)^2 times this at the
  /// fit's depth z, both ways (down to min_scale times); in grasping (Algorithm 3) it only
  /// grows beyond `depth`.
  double score = 0.015;
  double depth = 1.8;        ///< [m]
  double min_scale = 0.3;    ///< the bound's floor, as a share of `score`
  double min_fitness = 0.5;  ///< ... or whose share of matched template points falls below
  double max_speed = 4.0;    ///< [m/s] ... or that jumps faster than a hand moves

  /// @throws std::invalid_argument naming the field out of its domain
  void validate() const {
    if (!(score > 0.0) || !(depth > 0.0))
      throw std::invalid_argument("LossParams: score and depth must be > 0");
    if (!(min_scale > 0.0 && min_scale <= 1.0))
      throw std::invalid_argument("LossParams: min_scale must be in (0, 1]");
    if (!(min_fitness >= 0.0 && min_fitness <= 1.0))
      throw std::invalid_argument("LossParams: min_fitness must be in [0, 1]");
    if (!(max_speed > 0.0))
      throw std::invalid_argument("LossParams: max_speed must be > 0");
  }
};

/// The loss test.
class LossTest {
 public:
  /// `gestures`: Algorithm 2, whose gesture templates' bound follows the depth noise both ways.
  LossTest(const LossParams& params, bool gestures, const TemplateSet& set)
      : p_(params), gestures_(gestures), set_(set) {}

  /// Whether fit c is believable by its score and fitness.
  [[nodiscard]] bool believable(const Candidate& c) const {
    if (!std::isfinite(c.score))
      return false;
    if (!p_.enabled)
      return true;
    // A gesture's residual at a true fit is mostly the depth noise, which grows with z^2; in
    // a grasping scene the hand and the object hide parts of each other at any depth.
    const double z = c.T_camera_model.translation().z();
    const double depth = z * z / (p_.depth * p_.depth);
    const Template* t = set_.find(c.template_name);
    const bool gesture = gestures_ && t != nullptr && t->kind == TemplateKind::gesture;
    const double bound = p_.score * (gesture ? std::max(p_.min_scale, depth) : std::max(1.0, depth));
    return !(c.score > bound || c.fitness < p_.min_fitness);
  }

  /// ... and by its motion: track m's fit c, where it was predicted at `predicted`, moved no
  /// faster than max_speed over the `elapsed_s` [s] since m was last seen.
  [[nodiscard]] bool believable(const Candidate& c, const TrackMemory& m,
                                const Eigen::Isometry3d& predicted, double elapsed_s) const {
    if (!believable(c))
      return false;
    if (!p_.enabled || !m.active)
      return true;
    const double jump = (c.T_camera_model.translation() - predicted.translation()).norm();
    return !(jump > p_.max_speed * elapsed_s);
  }

  [[nodiscard]] const LossParams& params() const noexcept { return p_; }

 private:
  const LossParams& p_;
  bool gestures_;
  const TemplateSet& set_;
};

/// The recheck (gesture tracks only): a track that stays believable but fits worse than it
/// did may have slid off the hand, as halfway through a gesture change, where no template fits.
struct RecheckParams {
  bool enabled = true;      ///< false: never
  double ratio = 1.15;      ///< a fit above this times the track's level is worse
  int frames = 3;           ///< worse frames in a row before a search around the anchor
  int patience = 15;        ///< worse frames in a row before the new level is the track's
  double level_rate = 0.1;  ///< the level's running mean: one frame's weight

  /// @throws std::invalid_argument naming the field out of its domain
  void validate() const {
    if (!(ratio >= 1.0) || frames < 1 || patience < 1)
      throw std::invalid_argument(
          "RecheckParams: ratio must be >= 1, frames and patience >= 1");
    if (!(level_rate > 0.0 && level_rate <= 1.0))
      throw std::invalid_argument("RecheckParams: level_rate must be in (0, 1]");
  }
};

/// The recheck. A track whose best fit `cs` scores worse than its level is also started from
/// its anchor (the last pose at the level) and the better fit kept; if it stays worse, a
/// search around the anchor runs at `frames` such frames, and at `patience` the new level is
/// taken as the track's. Returns true when the search's fit replaced the track (then in
/// `cs`, and remembered at `stamp_s` [s]).
inline bool recheck(const RecheckParams& p, TrackMemory& m, std::span<const std::size_t> tpls,
                    int k, const Searcher& search, CandidateSet& cs, double stamp_s) {
  if (!p.enabled)
    return false;
  const auto at_level = [&](double score) { return m.level > 0.0 && score <= p.ratio * m.level; };
  if (m.level > 0.0 && !at_level(cs.best_fit().score))
    cs.keep_better(search.track_all(tpls, k, m.anchor));
  if (m.level <= 0.0 || at_level(cs.best_fit().score)) {
    const double s = cs.best_fit().score;
    m.level = m.level <= 0.0 ? s : m.level + p.level_rate * (s - m.level);
    m.anchor = cs.best_fit().T_camera_model;
    m.worse = 0;
    return false;
  }
  ++m.worse;
  // The search's fit is the track's now, but not its level: the doubt runs on (a fit found
  // halfway through a gesture change is not yet the new gesture's).
  if (m.worse == p.frames && cs.keep_better(search.search_all_around(tpls, k, m.anchor))) {
    m.restart_keeping_level(tpls[cs.best], cs.best_fit().T_camera_model, stamp_s);
    return true;
  }
  if (m.worse >= p.patience) {
    m.level = cs.best_fit().score;
    m.anchor = cs.best_fit().T_camera_model;
    m.worse = 0;
  }
  return false;
}

}  // namespace handpose
