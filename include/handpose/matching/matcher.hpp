// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <numbers>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <handpose/cloud/concept.hpp>
#include <handpose/cloud/eigen.hpp>
#include <handpose/cloud/voxel.hpp>
#include <handpose/core/random.hpp>
#include <handpose/core/template_set.hpp>
#include <handpose/detail/geodesic.hpp>
#include <handpose/registration/icp.hpp>
#include <handpose/registration/stochastic_icp.hpp>
#include <handpose/search/kdtree.hpp>
#include <handpose/segmentation/common.hpp>

namespace handpose {

/// What the matcher is doing (FrameResult::state).
enum class TrackState : std::uint8_t {
  empty,        ///< no usable cluster in the frame: nothing tracked
  searching,    ///< a full stochastic search ran this frame (first frame, or after a loss)
                ///< and started the track (the searches that confirm or recheck a running
                ///< track, MatcherParams::confirm_searches and recheck, report `tracking`)
  tracking,     ///< standard ICP from the previous (predicted) pose
  interaction,  ///< the hand holds the object: one interaction template tracks both
  lost,         ///< the track was lost this frame and could not be re-initialised yet
};

[[nodiscard]] inline const char* state_name(TrackState s) noexcept {
  switch (s) {
    case TrackState::searching:
      return "searching";
    case TrackState::tracking:
      return "tracking";
    case TrackState::interaction:
      return "interaction";
    case TrackState::lost:
      return "lost";
    case TrackState::empty:
      break;
  }
  return "empty";
}

/// Which of the paper's algorithms runs.
enum class MatchMode : std::uint8_t {
  automatic,  ///< grasping when the template set holds object templates, else gestures
  gestures,   ///< Algorithm 2: static gestures
  grasping,   ///< Algorithm 3: hand and object, apart then in contact
};

/// How a candidate template is judged.
enum class MatchScore : std::uint8_t {
  /// RMS of template -> data and data -> template distances, the data side over the cluster
  /// points within the template's reach: a compact wrong template that hides inside the data
  /// (a fist inside an open hand) leaves data uncovered. The default.
  symmetric,
  /// The paper's: the RMSE of the template's points to the data (template -> data only).
  rmse,
};

/// Parameters of PoseMatcher.
struct MatcherParams {
  MatchMode mode = MatchMode::automatic;
  MatchScore score = MatchScore::symmetric;
  /// Gesture templates tried (Algorithm 2); empty = every gesture template of the set.
  std::vector<std::string> gestures;
  /// Hand templates while the hand approaches the object (Algorithm 3).
  std::vector<std::string> approach = {"approach_1", "approach_2", "approach_3"};
  /// Templates are voxel-downsampled to at most this many points (0 = as they are).
  std::size_t model_points = 400;
  StochasticIcpParams search{};  ///< the initialising search (paper: 50 x 10 + 30)
  IcpParams track{.max_iterations = 30, .tolerance = 1e-4, .max_correspondence_distance = 0.05};
  /// The tracking ICP in a grasping scene (Algorithm 3), where the hand and the object hide
  /// parts of each other (and the table cuts both): pairs farther than 2 cm, and the farthest
  /// fifth of the rest, are left out, so the hidden part of a template does not drag it.
  IcpParams contact_track{.max_iterations = 30,
                          .tolerance = 1e-4,
                          .max_correspondence_distance = 0.02,
                          .trim_fraction = 0.2};
  std::uint64_t seed = 0;
  int num_threads = 1;  ///< stochastic restarts in parallel; 0 = all cores

  // Clusters that can be a hand or an object.
  std::size_t min_cluster_points = 100;
  double max_cluster_extent = 0.7;  ///< [m] a hand with its forearm fits; a wall does not
  /// A new hand search starts on the cluster nearest the camera among those holding at least
  /// this share of the largest one's points (a hand held out in front of a body, as in the NYU
  /// frames, where no background plane is left to remove); 1 = always the largest.
  double hand_cluster_share = 0.25;
  /// [m] With no background removed (update()'s `background_removed`; HandPoseEstimator
  /// when no plane came off), a cluster wider than this is no hand but may hold one before a
  /// body at its depth (a sensor close to a person, as the SR305 frames): a new hand search
  /// takes instead its front, the points within crop_radius of its point nearest the camera
  /// (and a second, see crop_geodesic). 0 = never. (With a wall removed, a hand's cluster with its
  /// forearm is often wider.)
  double crop_extent = 0.45;
  double crop_radius = 0.15;  ///< [m] a hand's reach from its fingertips
  /// A wide cluster (crop_extent) also gets a second front, around its end farthest from its
  /// centre along its surface (its geodesic extremity: the fingertips of an arm held out
  /// sideways, or reaching down from above, where the point nearest the camera is on the body
  /// or the arm), when that lies beyond crop_radius from the first; a new search runs on both
  /// and keeps the better fit.
  bool crop_geodesic = true;

  // The tracking module (beyond the paper); each part switchable.
  bool predict = true;  ///< constant velocity on SE(3) before ICP
  /// [m] a prediction that moves a track farther than this in one frame is checked against
  /// ICP from the track's last pose (a sliding fit accelerates itself); infinity = never.
  double second_start_step = 0.02;
  bool detect_loss = true;
  /// [m] a track whose score passes this at loss_depth is lost. For gestures (Algorithm 2)
  /// the bound follows the Kinect's depth noise: (z / loss_depth)^2 times this at the track's
  /// depth z (down to 0.3 times); in grasping (Algorithm 3) it only grows beyond loss_depth.
  double loss_score = 0.015;
  double loss_depth = 1.8;   ///< [m]
  double min_fitness = 0.5;  ///< ... or whose share of matched template points falls below
  double max_speed = 4.0;    ///< [m/s] ... or that jumps faster than a hand moves
  double frame_interval = 1.0 / 30.0;  ///< [s]
  /// On a loss, first a stochastic search confined within this rotation of the last good pose
  /// (then, if that fails too, the full search).
  bool local_reinit = true;
  double reinit_rotation = 30.0 * std::numbers::pi / 180.0;
  /// Gesture tracks (Algorithm 2) only; in a grasping scene touch and occlusion move the
  /// scores anyway. A track a full search found is searched for again on each of this many
  /// frames after (each frame draws other restarts), and the better fit kept: one search's
  /// pick, far from the camera or in heavy noise, is sometimes a hand turned upside down.
  /// 0 = never.
  int confirm_searches = 2;
  /// Gesture tracks only. A track that stays believable but fits worse than it did (its
  /// score above recheck_ratio times its running level) may have slid off the hand, as
  /// halfway through a gesture change, where no template fits: it is also started from its
  /// anchor (the last pose at the level) and the better fit kept; at recheck_frames such
  /// frames in a row a search runs around the anchor (as on a loss), and at recheck_patience
  /// the new level is taken as the track's.
  bool recheck = true;
  double recheck_ratio = 1.15;
  int recheck_frames = 3;
  int recheck_patience = 15;
  /// Hysteresis on the gesture label (LabelHysteresis): another template takes over when its
  /// relative lead over the current one, summed over the frames (a frame behind subtracts),
  /// reaches switch_margin x switch_frames: in one frame on a clear change, in switch_frames
  /// frames at a lead of switch_margin, later on a smaller steady lead.
  bool smooth = true;
  double switch_margin = 0.08;
  int switch_frames = 2;
  /// The score's data -> template term compares the gesture templates on the same points: for
  /// each it counts the cluster points within the box, in the hand frame, that spans all the
  /// gesture templates matched across (x, the hand's width) and depth (z, the palm normal),
  /// and its own length (y, wrist to fingertips: the forearm beyond its wrist stays out).
  /// Off, each template's own box: a narrower template leaves out, uncounted, cluster points
  /// that a wider one has to cover, and wins on that alone.
  /// Gestures (Algorithm 2) only: in a grasping scene the object lies within that width of
  /// the hand (with it, `ball`'s object error with doubled noise went from 7.8 to 11.9 mm).
  bool shared_score_box = true;

  void validate() const {
    search.validate();
    track.validate();
    contact_track.validate();
    if (num_threads < 0)
      throw std::invalid_argument("MatcherParams: num_threads must be >= 0");
    if (!(second_start_step > 0.0))
      throw std::invalid_argument("MatcherParams: second_start_step must be > 0");
    if (!(loss_score > 0.0) || !(loss_depth > 0.0))
      throw std::invalid_argument("MatcherParams: loss_score and loss_depth must be > 0");
    if (!(min_fitness >= 0.0 && min_fitness <= 1.0))
      throw std::invalid_argument("MatcherParams: min_fitness must be in [0, 1]");
    if (!(max_speed > 0.0) || !(frame_interval > 0.0))
      throw std::invalid_argument("MatcherParams: max_speed and frame_interval must be > 0");
    if (confirm_searches < 0)
      throw std::invalid_argument("MatcherParams: confirm_searches must be >= 0");
    if (!(recheck_ratio >= 1.0) || recheck_frames < 1 || recheck_patience < 1)
      throw std::invalid_argument(
          "MatcherParams: recheck_ratio must be >= 1, recheck_frames and recheck_patience >= 1");
    if (!(switch_margin >= 0.0) || switch_frames < 1)
      throw std::invalid_argument("MatcherParams: switch_margin must be >= 0, switch_frames >= 1");
    if (!(hand_cluster_share > 0.0 && hand_cluster_share <= 1.0))
      throw std::invalid_argument("MatcherParams: hand_cluster_share must be in (0, 1]");
    if (!(max_cluster_extent > 0.0))
      throw std::invalid_argument("MatcherParams: max_cluster_extent must be > 0");
    if (!(crop_extent >= 0.0) || !(crop_radius > 0.0))
      throw std::invalid_argument("MatcherParams: crop_extent must be >= 0, crop_radius > 0");
  }
};

/// One candidate template's fit in a frame.
struct Candidate {
  std::string template_name;
  double rmse = std::numeric_limits<double>::infinity();   ///< [m] template -> data (paper)
  double score = std::numeric_limits<double>::infinity();  ///< [m] what decides (MatchScore)
  double probability = 0.0;  ///< p_i = (1/score_i) / sum_j (1/score_j) (the paper's form)
  double fitness = 0.0;
  Eigen::Isometry3d T_camera_model = Eigen::Isometry3d::Identity();
};

/// A tracked thing: the hand, or the object.
struct Track {
  std::string role;           ///< "hand" or "object"
  std::string template_name;  ///< the chosen template
  Eigen::Isometry3d T_camera_model = Eigen::Isometry3d::Identity();
  double rmse = std::numeric_limits<double>::infinity();
  double score = std::numeric_limits<double>::infinity();
  double fitness = 0.0;
  std::vector<Candidate> candidates;  ///< every template tried this frame
  int cluster = -1;                   ///< the cluster (Clustering id) it was matched to
};

/// Per-stage wall times of a frame [ms].
struct StageTimings {
  double planes = 0.0, clusters = 0.0, matching = 0.0, total = 0.0;
};

/// The result of a frame.
struct FrameResult {
  int frame = 0;
  TrackState state = TrackState::empty;
  std::vector<Track> tracks;  ///< empty when nothing is tracked
  std::size_t cluster_count = 0;
  StageTimings timings_ms;
  /// The track of a role, or nullptr.
  [[nodiscard]] const Track* track(std::string_view role) const {
    for (const auto& t : tracks) {
      if (t.role == role)
        return &t;
    }
    return nullptr;
  }
};

/// Hysteresis on a label chosen frame by frame by the lowest score (PoseMatcher's gesture
/// label). The best other label gathers evidence against the current one: each frame its
/// relative lead, 1 - its score / the current's (negative while it is behind; the sum is kept
/// at 0 or above). It takes over once the sum reaches margin x frames: at once on a clear
/// change (the old template fits 30-40% worse on a gesture change's first frame), in `frames`
/// frames at a lead of `margin`, and later on a small lead held over many frames, where a
/// per-frame bound would keep whichever label came first for good; a lead that comes and goes
/// does not switch (two templates that fit the data equally well keep the current label).
class LabelHysteresis {
 public:
  static constexpr std::size_t none = std::numeric_limits<std::size_t>::max();

  /// Forgets the challenger (a new track, or a new current label from elsewhere).
  void reset() noexcept {
    challenger_ = none;
    evidence_ = 0.0;
  }

  /// The label to report this frame, given the current one and each label's score (a
  /// non-finite score: that label failed). `current` out of range: the best is returned.
  /// @throws std::invalid_argument for a margin < 0 or frames < 1
  [[nodiscard]] std::size_t update(std::size_t current, std::span<const double> scores,
                                   double margin, int frames) {
    if (!(margin >= 0.0) || frames < 1)
      throw std::invalid_argument("LabelHysteresis: margin must be >= 0, frames >= 1");
    std::size_t best = 0;
    for (std::size_t i = 1; i < scores.size(); ++i) {
      if (scores[i] < scores[best])
        best = i;
    }
    if (current >= scores.size() || !std::isfinite(scores[current])) {
      reset();
      return best;  // no current label, or it failed outright
    }
    if (best != current && best != challenger_) {
      reset();  // a new challenger starts afresh
      challenger_ = best;
    }
    if (challenger_ >= scores.size() || challenger_ == current)
      return current;
    const double lead =
        std::isfinite(scores[challenger_]) ? 1.0 - scores[challenger_] / scores[current] : -1.0;
    evidence_ = std::max(0.0, evidence_ + lead);
    if (evidence_ >= margin * frames) {
      const std::size_t next = challenger_;
      reset();
      return next;
    }
    return current;
  }

 private:
  std::size_t challenger_ = none;
  double evidence_ = 0.0;
};

namespace detail {

/// A cluster's points, copied out of the frame, with its tree.
struct ClusterCloud {
  int id = -1;
  bool front = false;  ///< a front of a wider cluster of the same id (MatcherParams::crop_extent)
  std::vector<Eigen::Vector3f> points;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  double extent = 0.0;  ///< the longest side of its axis-aligned box [m]
  std::unique_ptr<KdTree<std::vector<Eigen::Vector3f>>> tree;
  /// Sets centroid and extent from the points (at least one).
  void measure() {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector3d hi = -lo;
    centroid.setZero();
    for (const auto& q : points) {
      centroid += q.cast<double>();
      lo = lo.cwiseMin(q.cast<double>());
      hi = hi.cwiseMax(q.cast<double>());
    }
    centroid /= static_cast<double>(points.size());
    extent = (hi - lo).maxCoeff();
  }
  /// ICP's search structure over the tree, made at the first use and shared by every ICP run
  /// and placement test on this cluster in the frame (the matcher's own thread only).
  mutable std::unique_ptr<IcpEngine<std::vector<Eigen::Vector3f>>> engine;
  [[nodiscard]] const IcpEngine<std::vector<Eigen::Vector3f>>& icp_engine() const {
    if (!engine)
      engine = std::make_unique<IcpEngine<std::vector<Eigen::Vector3f>>>(*tree);
    return *engine;
  }
};

/// A template prepared for matching: downsampled, its reach from its centroid.
struct PreparedTemplate {
  const Template* source = nullptr;
  std::vector<Eigen::Vector3f> cloud;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  double reach = 0.0;
  /// The score's box in the model frame: the cloud's, or wider (MatcherParams::shared_score_box)
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  /// Over `cloud`, in the model's frame: the score's data -> template distances are found
  /// there (rigid motions keep distances), so no tree is built per frame.
  std::unique_ptr<KdTree<std::vector<Eigen::Vector3f>>> tree;
  ModelPoints model;  ///< `cloud` as ICP takes it (centred, in Morton order), made once
};

/// Relative motion between two poses: the SE(3) step from a to b, as an isometry.
inline Eigen::Isometry3d step_between(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return b * a.inverse();
}

}  // namespace detail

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
class PoseMatcher {
 public:
  /// @throws std::invalid_argument for invalid parameters, an empty set, a named template
  ///         that is missing, or no gesture template
  explicit PoseMatcher(TemplateSet templates, MatcherParams params = {})
      : set_(std::move(templates)), p_(std::move(params)) {
    p_.validate();
    if (set_.size() == 0)
      throw std::invalid_argument("PoseMatcher: the template set is empty");
    grasping_ = p_.mode == MatchMode::grasping ||
                (p_.mode == MatchMode::automatic && !set_.of_kind(TemplateKind::object).empty());
    prepared_.reserve(set_.templates.size());
    for (const auto& t : set_.templates) {
      detail::PreparedTemplate pt;
      pt.source = &t;
      pt.cloud = p_.model_points > 0 ? voxel_downsample_to(t.cloud, p_.model_points) : t.cloud;
      for (const auto& q : pt.cloud)
        pt.centroid += q.cast<double>();
      pt.centroid /= static_cast<double>(pt.cloud.size());
      pt.lo = pt.hi = pt.centroid;
      for (const auto& q : pt.cloud) {
        pt.reach = std::max(pt.reach, (q.cast<double>() - pt.centroid).norm());
        pt.lo = pt.lo.cwiseMin(q.cast<double>());
        pt.hi = pt.hi.cwiseMax(q.cast<double>());
      }
      pt.model.assign(pt.cloud);
      prepared_.push_back(std::move(pt));
      // After the move: the tree refers to the cloud where it stays (prepared_ is reserved,
      // and moving the matcher moves the vector's buffer, not its elements).
      prepared_.back().tree =
          std::make_unique<KdTree<std::vector<Eigen::Vector3f>>>(prepared_.back().cloud);
    }
    const auto pick = [&](const std::vector<std::string>& names, TemplateKind kind) {
      std::vector<std::size_t> out;
      if (names.empty()) {
        for (std::size_t i = 0; i < set_.templates.size(); ++i) {
          if (set_.templates[i].kind == kind)
            out.push_back(i);
        }
      }
      for (const auto& n : names) {
        const Template& t = set_.at(n);  // throws for a missing name
        out.push_back(static_cast<std::size_t>(&t - set_.templates.data()));
      }
      return out;
    };
    gestures_ = pick(p_.gestures, TemplateKind::gesture);
    if (gestures_.empty())
      throw std::invalid_argument("PoseMatcher: no gesture template to match");
    if (grasping_) {
      objects_ = pick({}, TemplateKind::object);
      interactions_ = pick({}, TemplateKind::interaction);
      std::vector<std::string> present;
      for (const auto& n : p_.approach) {
        if (set_.find(n) != nullptr)
          present.push_back(n);
      }
      approach_ = present.empty() ? gestures_ : pick(present, TemplateKind::gesture);
    }
    if (p_.shared_score_box && !grasping_)
      share_boxes();
  }

  [[nodiscard]] const TemplateSet& templates() const noexcept { return set_; }
  [[nodiscard]] const MatcherParams& params() const noexcept { return p_; }
  [[nodiscard]] bool grasping() const noexcept { return grasping_; }

  /// Forgets every track: the next frame searches afresh.
  void reset() {
    hand_ = {};
    object_ = {};
    frame_ = 0;
    interacting_ = false;
    retry_in_ = 0;
  }

  /// One frame: the clusters of cloud[indices] (Clustering labels, one per entry of
  /// `indices`; indices empty = the whole cloud). Fills `out` (its timings are the caller's).
  /// `background_removed` false: nothing (no wall, no table) was taken from behind the
  /// clusters, so a cluster wider than crop_extent may be a person with the hand held before
  /// them, and a new hand search takes its front (see MatcherParams::crop_extent).
  template <point_cloud Cloud>
  void update(const Cloud& cloud, std::span<const std::uint32_t> indices, const Clustering& c,
              FrameResult& out, bool background_removed = true) {
    out.frame = frame_;
    out.tracks.clear();
    out.state = TrackState::empty;
    crop_ = !background_removed && p_.crop_extent > 0.0;
    gather(cloud, indices, c);
    out.cluster_count = cluster_count_;
    if (grasping_)
      update_grasping(out);
    else
      update_gestures(out);
    ++frame_;
  }

 private:
  static constexpr double min_loss_scale = 0.3;  // the loss bound's floor, as a share
  static constexpr double level_rate = 0.1;      // a track's score level: one frame's weight
  static constexpr double geodesic_cell = 0.02;  // [m] a geodesic front's voxels, each
  static constexpr double geodesic_link = 2.0;   // linked to those within this many cells
  struct TrackMemory {
    bool active = false;
    std::size_t tpl = 0;  // the reported template
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    Eigen::Isometry3d velocity = Eigen::Isometry3d::Identity();  // per frame, camera frame
    bool has_velocity = false;
    LabelHysteresis label;  // over the positions in the template list the track is run with
    int missing = 0;        // frames without a cluster
    double level = 0.0;     // running score of the track's fits (0: none yet)
    int worse = 0;          // frames in a row above recheck_ratio x level
    Eigen::Isometry3d anchor = Eigen::Isometry3d::Identity();  // the last pose at the level
    int confirm = 0;  // full searches still to run on a track a full search found
  };

  // MatcherParams::shared_score_box: the gesture templates matched against each other get
  // their boxes' union across x and z.
  void share_boxes() {
    Eigen::Vector3d lo = prepared_[gestures_.front()].lo, hi = prepared_[gestures_.front()].hi;
    for (const std::size_t t : gestures_) {
      lo = lo.cwiseMin(prepared_[t].lo);
      hi = hi.cwiseMax(prepared_[t].hi);
    }
    for (const std::size_t t : gestures_) {
      auto& pt = prepared_[t];
      pt.lo.x() = lo.x();
      pt.lo.z() = lo.z();
      pt.hi.x() = hi.x();
      pt.hi.z() = hi.z();
    }
  }

  // --- Frame data ------------------------------------------------------------------------

  // An empty point buffer, one of the last frame's when there is one.
  [[nodiscard]] std::vector<Eigen::Vector3f> spare_points() {
    std::vector<Eigen::Vector3f> v;
    if (!spare_points_.empty()) {
      v = std::move(spare_points_.back());
      spare_points_.pop_back();
      v.clear();
    }
    return v;
  }

  template <point_cloud Cloud>
  void gather(const Cloud& cloud, std::span<const std::uint32_t> indices, const Clustering& c) {
    // The last frame's point buffers are kept for this one's clusters (a fresh page costs
    // more than the copy into it).
    for (auto& cc : clusters_)
      spare_points_.push_back(std::move(cc.points));
    clusters_.clear();
    cluster_count_ = 0;
    if (c.cluster_count <= 0)
      return;
    std::vector<detail::ClusterCloud>& all = all_;  // one per label; its room is kept
    all.clear();
    all.resize(static_cast<std::size_t>(c.cluster_count));
    std::vector<std::uint8_t>& wanted = wanted_;  // clusters large enough to keep
    wanted.assign(all.size(), 0);
    for (std::size_t l = 0; l < all.size() && l < c.sizes.size(); ++l) {
      if (c.sizes[l] < p_.min_cluster_points)
        continue;
      wanted[l] = 1;
      all[l].points = spare_points();
      all[l].points.reserve(c.sizes[l]);
    }
    for (std::size_t k = 0; k < c.labels.size(); ++k) {
      const std::int32_t l = c.labels[k];
      if (l < 0 || wanted[static_cast<std::size_t>(l)] == 0)
        continue;
      const std::size_t i = indices.empty() ? k : indices[k];
      all[static_cast<std::size_t>(l)].points.push_back(point3d(cloud, i).template cast<float>());
    }
    for (std::size_t l = 0; l < all.size(); ++l) {
      auto& cc = all[l];
      cc.id = static_cast<int>(l);
      if (cc.points.size() < p_.min_cluster_points)
        continue;
      cc.measure();
      if (cc.extent > p_.max_cluster_extent) {
        spare_points_.push_back(std::move(cc.points));  // too wide (a wall), its buffer kept
        continue;
      }
      clusters_.push_back(std::move(cc));
    }
    // A cluster wider than a hand may hold a hand before a body at its depth: its front, the
    // points within crop_radius of its point nearest the camera, is a cluster of its own
    // (with the same id) for a new hand search (search_cluster); a second front, at its
    // geodesic extremity, is made only when a new search runs (geodesic_fronts()). Room is
    // kept for it, so the trees' clouds do not move.
    cluster_count_ = clusters_.size();
    geodesic_done_ = !crop_ || !p_.crop_geodesic;
    if (crop_) {
      clusters_.reserve(3 * cluster_count_);
      for (std::size_t l = 0; l < cluster_count_; ++l) {
        if (clusters_[l].extent > p_.crop_extent)
          add_front(l, nearest_to_camera(clusters_[l].points));
      }
    }
    // Trees over the kept clusters (their point vectors no longer move).
    for (auto& cc : clusters_)
      cc.tree = std::make_unique<KdTree<std::vector<Eigen::Vector3f>>>(cc.points);
  }

  // Appends the front of wide cluster l around `at` (the points within crop_radius of it),
  // without its tree; nothing when it holds fewer than min_cluster_points.
  void add_front(std::size_t l, const Eigen::Vector3f& at) {
    const float r2 = static_cast<float>(p_.crop_radius * p_.crop_radius);
    detail::ClusterCloud crop;
    crop.id = clusters_[l].id;
    crop.front = true;
    crop.points = spare_points();
    for (const auto& q : clusters_[l].points) {
      if ((q - at).squaredNorm() <= r2)
        crop.points.push_back(q);
    }
    if (crop.points.size() < p_.min_cluster_points) {
      spare_points_.push_back(std::move(crop.points));
      return;
    }
    crop.measure();
    clusters_.push_back(std::move(crop));
  }

  // Once a frame, before its first new search: each wide cluster's second front, around the
  // end farthest from its centre along its surface (MatcherParams::crop_geodesic), when that
  // lies beyond crop_radius from its first front.
  void geodesic_fronts() {
    if (geodesic_done_)
      return;
    geodesic_done_ = true;
    const std::size_t before = clusters_.size();
    for (std::size_t l = 0; l < cluster_count_; ++l) {
      const auto& c = clusters_[l];
      if (c.extent <= p_.crop_extent)
        continue;
      const Eigen::Vector3f end = detail::geodesic_extremity(
          c.points, c.centroid.cast<float>(), geodesic_cell, geodesic_link * geodesic_cell);
      if ((end - nearest_to_camera(c.points)).norm() > p_.crop_radius)
        add_front(l, end);
    }
    for (std::size_t j = before; j < clusters_.size(); ++j)
      clusters_[j].tree =
          std::make_unique<KdTree<std::vector<Eigen::Vector3f>>>(clusters_[j].points);
  }

  // The point least deep (nearest the camera along its axis); at least one point.
  [[nodiscard]] static Eigen::Vector3f nearest_to_camera(const std::vector<Eigen::Vector3f>& ps) {
    Eigen::Vector3f front = ps.front();
    for (const auto& q : ps) {
      if (q.z() < front.z())
        front = q;
    }
    return front;
  }

  // The cluster nearest to a point (or -1 when none is within max_distance).
  [[nodiscard]] int nearest_cluster(const Eigen::Vector3d& at, double max_distance,
                                    int exclude = -1) const {
    int best = -1;
    double bd = max_distance;
    for (std::size_t k = 0; k < clusters_.size(); ++k) {
      if (static_cast<int>(k) == exclude)
        continue;
      const double d = (clusters_[k].centroid - at).norm();
      if (d < bd) {
        bd = d;
        best = static_cast<int>(k);
      }
    }
    return best;
  }

  // The cluster that holds template tpl placed at T: the one most of its points (a sample
  // of 64) lie within 2 cm of; -1 when none holds a quarter of them.
  [[nodiscard]] int cluster_at(std::size_t tpl, const Eigen::Isometry3d& T,
                               int exclude = -1) const {
    const auto& cloud = prepared_[tpl].cloud;
    const std::size_t stride = std::max<std::size_t>(1, cloud.size() / 64);
    int best = -1;
    std::size_t best_count = 0, samples = 0;
    for (std::size_t k = 0; k < clusters_.size(); ++k) {
      if (static_cast<int>(k) == exclude)
        continue;
      std::size_t count = 0;
      samples = 0;
      for (std::size_t i = 0; i < cloud.size(); i += stride, ++samples) {
        if (clusters_[k].icp_engine().any_within(T * cloud[i].cast<double>(), 0.02))
          ++count;
      }
      if (count > best_count) {
        best_count = count;
        best = static_cast<int>(k);
      }
    }
    return best_count * 4 >= samples && samples > 0 ? best : -1;
  }

  // The cluster a new hand search starts on: the one nearest the camera (by its centroid)
  // among those with at least hand_cluster_share of the largest's points; ties and share 1:
  // the largest.
  [[nodiscard]] int search_cluster(int exclude = -1) const {
    // A cluster wider than crop_extent is not a hand: its front stands in for it.
    const auto eligible = [&](std::size_t k) {
      return static_cast<int>(k) != exclude && !(crop_ && clusters_[k].extent > p_.crop_extent);
    };
    std::size_t largest = 0;
    for (std::size_t k = 0; k < clusters_.size(); ++k) {
      if (eligible(k))
        largest = std::max(largest, clusters_[k].points.size());
    }
    const double floor = p_.hand_cluster_share * static_cast<double>(largest);
    int best = -1;
    for (std::size_t k = 0; k < clusters_.size(); ++k) {
      const auto& c = clusters_[k];
      if (!eligible(k) || static_cast<double>(c.points.size()) < floor)
        continue;
      if (best < 0) {
        best = static_cast<int>(k);
        continue;
      }
      const auto& b = clusters_[static_cast<std::size_t>(best)];
      const double dc = c.centroid.norm(), db = b.centroid.norm();
      if (p_.hand_cluster_share < 1.0 ? (dc < db || (dc == db && c.points.size() > b.points.size()))
                                      : c.points.size() > b.points.size())
        best = static_cast<int>(k);
    }
    return best;
  }

  // --- Fitting ---------------------------------------------------------------------------

  [[nodiscard]] std::uint64_t seed_for(std::size_t tpl, std::uint64_t salt) const {
    return splitmix64(
        p_.seed ^ splitmix64(static_cast<std::uint64_t>(frame_) * 1000003u + tpl * 7919u + salt));
  }

  // Scores a registration of template tpl onto cluster k.
  [[nodiscard]] Candidate judge(std::size_t tpl, int k, const IcpResult& r) const {
    Candidate c;
    const auto& pt = prepared_[tpl];
    c.template_name = pt.source->name;
    c.T_camera_model = r.T_target_source;
    c.fitness = r.fitness;
    if (!r.ok())
      return c;
    c.rmse = r.rmse;
    if (p_.score == MatchScore::rmse) {
      c.score = r.rmse;
      return c;
    }
    c.score = std::sqrt((r.rmse * r.rmse + uncovered_ms(tpl, k, r.T_target_source, true)) / 2.0);
    return c;
  }

  // The score's data -> template part: the mean square distance of the cluster's points (at
  // most 800 of them) to template tpl placed at T. `boxed`: only the points inside the
  // template's score box (PreparedTemplate::lo, hi; 1 cm wider) count: a forearm beyond the wrist,
  // or a neighbour, is not the template's to cover.
  [[nodiscard]] double uncovered_ms(std::size_t tpl, int k, const Eigen::Isometry3d& T,
                                    bool boxed) const {
    const auto& pt = prepared_[tpl];
    const auto& cc = clusters_[static_cast<std::size_t>(k)];
    const Eigen::Isometry3d to_model = T.inverse();
    const Eigen::Vector3d lo = pt.lo.array() - 0.01, hi = pt.hi.array() + 0.01;
    const std::size_t stride = std::max<std::size_t>(1, cc.points.size() / 800);
    double sum = 0.0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < cc.points.size(); i += stride) {
      const Eigen::Vector3d q = cc.points[i].cast<double>();
      const Eigen::Vector3d m = to_model * q;
      if (boxed && ((m.array() < lo.array()).any() || (m.array() > hi.array()).any()))
        continue;
      const auto nb = pt.tree->nearest(m);
      if (nb) {
        sum += nb->squared_distance;
        ++n;
      }
    }
    return n > 0 ? sum / static_cast<double>(n) : 0.0;
  }

  // An object apart from the hand is seen whole and is the whole of its cluster: which
  // cluster holds it is decided by a score over all of both (a ball, or a bottle, fits the
  // end of a forearm too, where part of the template finds no data or the data runs on):
  // every cluster point counts, and a template point without a correspondence counts at the
  // correspondence bound of the ICP that placed it.
  [[nodiscard]] double whole_score(std::size_t tpl, int k, const Candidate& c) const {
    if (!std::isfinite(c.rmse))
      return std::numeric_limits<double>::infinity();
    const double cap = p_.contact_track.max_correspondence_distance;
    const double missing = c.fitness < 1.0 ? (1.0 - c.fitness) * cap * cap : 0.0;
    const double model_ms = c.fitness * c.rmse * c.rmse + missing;
    return std::sqrt((model_ms + uncovered_ms(tpl, k, c.T_camera_model, false)) / 2.0);
  }

  [[nodiscard]] Candidate search(std::size_t tpl, int k, const Eigen::Isometry3d* prior) const {
    StochasticIcpParams sp = p_.search;
    sp.seed = seed_for(tpl, prior ? 1 : 0);
    sp.num_threads = p_.num_threads;
    const auto& pt = prepared_[tpl];
    const auto& tree = *clusters_[static_cast<std::size_t>(k)].tree;
    if (prior != nullptr) {
      sp.max_rotation = p_.reinit_rotation;
      sp.translation_sigma = std::min(sp.translation_sigma, 0.03);
    }
    Candidate c = judge(tpl, k,
                        prior != nullptr ? stochastic_icp(pt.cloud, tree, sp, *prior)
                                         : stochastic_icp(pt.cloud, tree, sp));
    // In a grasping scene the search's fit is polished by the tracking ICP that leaves the
    // hidden parts out (contact_track); the better of the two is kept.
    if (grasping_ && std::isfinite(c.score))
      keep_better(c, refine(tpl, k, c.T_camera_model));
    return c;
  }

  static void keep_better(Candidate& c, Candidate other) {
    if (other.score < c.score)
      c = std::move(other);
  }

  [[nodiscard]] Candidate refine(std::size_t tpl, int k, const Eigen::Isometry3d& from) const {
    IcpParams ip = grasping_ ? p_.contact_track : p_.track;
    ip.num_threads = 1;
    const auto& engine = clusters_[static_cast<std::size_t>(k)].icp_engine();
    return judge(tpl, k, engine.run(prepared_[tpl].model, from, ip, detail::icp_scratch().ws));
  }

  static void set_probabilities(std::vector<Candidate>& cs) {
    std::vector<double> s;
    for (const auto& c : cs)
      s.push_back(std::isfinite(c.score) ? c.score : 1e9);
    const auto p = model_probabilities(s);
    for (std::size_t i = 0; i < cs.size(); ++i)
      cs[i].probability = p[i];
  }

  [[nodiscard]] static std::size_t best_of(const std::vector<Candidate>& cs) {
    std::size_t b = 0;
    for (std::size_t i = 1; i < cs.size(); ++i) {
      if (cs[i].score < cs[b].score)
        b = i;
    }
    return b;
  }

  // Whether a fit is a believable track (the loss detector).
  [[nodiscard]] bool plausible(const Candidate& c, const TrackMemory* m,
                               const Eigen::Isometry3d* predicted) const {
    if (!std::isfinite(c.score))
      return false;
    if (!p_.detect_loss)
      return true;
    // The Kinect's depth noise grows with z^2: a gesture's residual at a true fit is mostly
    // that noise, so its bound follows it both ways (a wrong gesture that fits a near hand to
    // 7 mm is no track at 1.2 m, where the right one fits to 2-3 mm). In a grasping scene
    // the hand reaches for, touches and holds the object, which hides parts of each from the
    // camera and merges their clusters: there residuals are larger at any depth, so the
    // bound only grows.
    const double z = c.T_camera_model.translation().z();
    const double depth = z * z / (p_.loss_depth * p_.loss_depth);
    const Template* t = set_.find(c.template_name);
    const bool gesture = !grasping_ && t != nullptr && t->kind == TemplateKind::gesture;
    const double bound =
        p_.loss_score * (gesture ? std::max(min_loss_scale, depth) : std::max(1.0, depth));
    if (c.score > bound || c.fitness < p_.min_fitness)
      return false;
    if (m != nullptr && m->active && predicted != nullptr) {
      const double jump = (c.T_camera_model.translation() - predicted->translation()).norm();
      if (jump > p_.max_speed * p_.frame_interval * std::max(1, m->missing + 1))
        return false;
    }
    return true;
  }

  // Runs `tpls` on cluster k: ICP from `from` (tracking) or stochastic search (from null;
  // around `prior` when given). Returns the candidates (probabilities set).
  [[nodiscard]] std::vector<Candidate> run(const std::vector<std::size_t>& tpls, int k,
                                           const Eigen::Isometry3d* from,
                                           const Eigen::Isometry3d* prior) const {
    std::vector<Candidate> cs;
    cs.reserve(tpls.size());
    for (const std::size_t t : tpls)
      cs.push_back(from != nullptr ? refine(t, k, *from) : search(t, k, prior));
    set_probabilities(cs);
    return cs;
  }

  // The pose a track is predicted at this frame.
  [[nodiscard]] Eigen::Isometry3d predicted(const TrackMemory& m) const {
    if (!p_.predict || !m.has_velocity)
      return m.T;
    Eigen::Isometry3d v = m.velocity;
    for (int i = 0; i < m.missing; ++i)
      v = m.velocity * v;
    return v * m.T;
  }

  // Commits a new pose to a track's memory.
  static void remember(TrackMemory& m, std::size_t tpl, const Eigen::Isometry3d& T,
                       bool continuing) {
    if (continuing && m.active) {
      Eigen::Isometry3d step = detail::step_between(m.T, T);
      if (m.missing > 0) {  // spread over the missed frames: keep the first-order estimate
        step = m.velocity;
      }
      m.velocity = step;
      m.has_velocity = true;
    } else {
      m.velocity = Eigen::Isometry3d::Identity();
      m.has_velocity = false;
      m.label.reset();
      m.level = 0.0;
      m.worse = 0;
      m.confirm = 0;
    }
    m.active = true;
    m.tpl = tpl;
    m.T = T;
    m.missing = 0;
  }

  // The recheck (MatcherParams::recheck). A track whose best fit `cs[best]` scores worse than
  // its level is also started from its anchor, the last pose at the level, and the better
  // fit kept; if it stays worse, a search around the anchor runs at recheck_frames frames,
  // and at recheck_patience the new level is taken as the track's. Returns true when the
  // search's fit replaced the track (then in `cs`, `best`, and remembered).
  bool recheck(TrackMemory& m, const std::vector<std::size_t>& tpls, int k,
               std::vector<Candidate>& cs, std::size_t& best) const {
    if (!p_.recheck || grasping_)
      return false;
    const auto at_level = [&](double score) {
      return m.level > 0.0 && score <= p_.recheck_ratio * m.level;
    };
    if (m.level > 0.0 && !at_level(cs[best].score)) {
      auto fa = run(tpls, k, &m.anchor, nullptr);
      const std::size_t fb = best_of(fa);
      if (fa[fb].score < cs[best].score) {
        cs = std::move(fa);
        best = fb;
      }
    }
    if (m.level <= 0.0 || at_level(cs[best].score)) {
      m.level = m.level <= 0.0 ? cs[best].score : m.level + level_rate * (cs[best].score - m.level);
      m.anchor = cs[best].T_camera_model;
      m.worse = 0;
      return false;
    }
    ++m.worse;
    if (m.worse == p_.recheck_frames) {
      auto ls = run(tpls, k, nullptr, &m.anchor);
      const std::size_t lb = best_of(ls);
      if (ls[lb].score < cs[best].score) {
        // The search's fit is the track's now, but not its level: the doubt runs on (a fit
        // found halfway through a gesture change is not yet the new gesture's).
        cs = std::move(ls);
        best = lb;
        const double level = m.level;
        const int worse = m.worse;
        const Eigen::Isometry3d anchor = m.anchor;
        remember(m, tpls[best], cs[best].T_camera_model, false);
        m.level = level;
        m.worse = worse;
        m.anchor = anchor;
        return true;
      }
    }
    if (m.worse >= p_.recheck_patience) {
      m.level = cs[best].score;
      m.anchor = cs[best].T_camera_model;
      m.worse = 0;
    }
    return false;
  }

  // Hysteresis on the label (LabelHysteresis): returns the position in `tpls` to report.
  [[nodiscard]] std::size_t smoothed(TrackMemory& m, const std::vector<Candidate>& cs,
                                     const std::vector<std::size_t>& tpls) {
    if (!p_.smooth || !m.active)
      return best_of(cs);
    const auto cur = std::find(tpls.begin(), tpls.end(), m.tpl);
    scores_.clear();
    for (const auto& c : cs)
      scores_.push_back(c.score);
    return m.label.update(static_cast<std::size_t>(cur - tpls.begin()), scores_, p_.switch_margin,
                          p_.switch_frames);
  }

  static Track make_track(const char* role, const std::vector<Candidate>& cs, std::size_t pick,
                          int cluster_id) {
    Track t;
    t.role = role;
    t.template_name = cs[pick].template_name;
    t.T_camera_model = cs[pick].T_camera_model;
    t.rmse = cs[pick].rmse;
    t.score = cs[pick].score;
    t.fitness = cs[pick].fitness;
    t.candidates = cs;
    t.cluster = cluster_id;
    return t;
  }

  // --- Algorithm 2 -----------------------------------------------------------------------

  // Tracks (or finds) one thing with the templates `tpls`; returns the state reached and
  // appends its track. `avoid`: a cluster index not to use.
  TrackState follow(TrackMemory& m, const std::vector<std::size_t>& tpls, const char* role,
                    FrameResult& out, int avoid = -1) {
    // Reports the candidates `fits` on cluster index `on`, template `pick` the track's.
    const auto report = [&](const std::vector<Candidate>& fits, std::size_t pick, int on) {
      out.tracks.push_back(
          make_track(role, fits, pick, clusters_[static_cast<std::size_t>(on)].id));
    };
    if (m.active) {
      const Eigen::Isometry3d pred = predicted(m);
      int k = cluster_at(m.tpl, pred, avoid);
      if (k < 0) {
        const double reach = 0.15 + p_.max_speed * p_.frame_interval * (m.missing + 1);
        k = nearest_cluster(pred * prepared_[m.tpl].centroid, reach, avoid);
      }
      if (k >= 0) {
        auto cs = run(tpls, k, &pred, nullptr);
        std::size_t best = best_of(cs);
        // A fit that slides (along a forearm, say) gains speed, and a constant-velocity start
        // carries it further each frame: when the prediction moves the track fast, the last
        // pose is a second start, and the better fit wins.
        if ((pred.translation() - m.T.translation()).norm() > p_.second_start_step) {
          auto still = run(tpls, k, &m.T, nullptr);
          const std::size_t sb = best_of(still);
          if (still[sb].score < cs[best].score) {
            cs = std::move(still);
            best = sb;
          }
        }
        if (plausible(cs[best], &m, &pred)) {
          if (m.confirm > 0 && !grasping_) {
            // Another full search (this frame's restarts differ): the better fit is kept.
            const int left = --m.confirm;
            auto fs = run(tpls, k, nullptr, nullptr);
            const std::size_t fb = best_of(fs);
            if (fs[fb].score < cs[best].score) {
              remember(m, tpls[fb], fs[fb].T_camera_model, false);
              m.confirm = left;
              report(fs, fb, k);
              return TrackState::tracking;
            }
          }
          if (recheck(m, tpls, k, cs, best)) {
            report(cs, best, k);
            return TrackState::tracking;
          }
          // The pose is the best fit's (all templates share the model frame); the label is
          // smoothed over frames.
          const std::size_t pick = smoothed(m, cs, tpls);
          remember(m, tpls[pick], cs[best].T_camera_model, true);
          Track t = make_track(role, cs, pick, clusters_[static_cast<std::size_t>(k)].id);
          t.T_camera_model = cs[best].T_camera_model;
          out.tracks.push_back(std::move(t));
          return TrackState::tracking;
        }
        // Lost: re-initialise around the last good pose, on the same cluster.
        if (p_.local_reinit) {
          const Eigen::Isometry3d last = m.T;
          auto ls = run(tpls, k, nullptr, &last);
          const std::size_t lb = best_of(ls);
          if (plausible(ls[lb], nullptr, nullptr)) {
            remember(m, tpls[lb], ls[lb].T_camera_model, false);
            report(ls, lb, k);
            return TrackState::searching;
          }
        }
      } else {
        ++m.missing;
        if (m.missing <= 3)
          return TrackState::lost;  // coast a few frames on the prediction
      }
      m = {};  // fall back to the full search
    }
    geodesic_fronts();
    int k = search_cluster(avoid);
    if (k < 0)
      return TrackState::empty;
    auto cs = run(tpls, k, nullptr, nullptr);
    std::size_t best = best_of(cs);
    // A front of a wider cluster: its other fronts are searched too, and the better fit kept.
    const detail::ClusterCloud& first = clusters_[static_cast<std::size_t>(k)];
    for (std::size_t j = 0; j < clusters_.size() && first.front; ++j) {
      const auto& c = clusters_[j];
      if (&c == &first || static_cast<int>(j) == avoid || !c.front || c.id != first.id)
        continue;
      auto other = run(tpls, static_cast<int>(j), nullptr, nullptr);
      const std::size_t ob = best_of(other);
      if (other[ob].score < cs[best].score) {
        cs = std::move(other);
        best = ob;
        k = static_cast<int>(j);
      }
    }
    if (!plausible(cs[best], nullptr, nullptr) && p_.detect_loss) {
      report(cs, best, k);
      return TrackState::lost;
    }
    remember(m, tpls[best], cs[best].T_camera_model, false);
    m.confirm = p_.confirm_searches;
    report(cs, best, k);
    return TrackState::searching;
  }

  void update_gestures(FrameResult& out) {
    if (clusters_.empty() && !hand_.active) {
      out.state = TrackState::empty;
      return;
    }
    out.state = follow(hand_, gestures_, "hand", out);
  }

  // --- Algorithm 3 -----------------------------------------------------------------------

  void update_grasping(FrameResult& out) {
    if (interacting_) {
      out.state = follow(hand_, held_, "hand", out);
      if (out.state == TrackState::tracking || out.state == TrackState::searching) {
        out.state = TrackState::interaction;
        push_held_object(out);
        return;
      }
      interacting_ = false;  // lost the interaction: start over
      hand_ = {};
      object_ = {};
      out.tracks.clear();
    }
    if (clusters_.empty()) {
      out.state = hand_.active || object_.active ? TrackState::lost : TrackState::empty;
      if (hand_.active)
        ++hand_.missing;
      if (object_.active)
        ++object_.missing;
      return;
    }
    // Merged? Both tracks predicted onto one cluster and no second cluster near either.
    if (hand_.active && object_.active) {
      const Eigen::Isometry3d ph = predicted(hand_), po = predicted(object_);
      const int kh = cluster_at(hand_.tpl, ph);
      const int ko = cluster_at(object_.tpl, po);
      if (kh >= 0 && kh == ko) {
        // Merged. A failed interaction search is retried every few frames, not every frame.
        if (retry_in_ <= 0) {
          if (try_interaction(kh, &ph, out))
            return;
          retry_in_ = 5;
        } else {
          --retry_in_;
        }
      }
    }
    if (!object_.active) {
      // Algorithm 3's start: which cluster is the object?
      if (clusters_.size() == 1) {
        if (try_interaction(0, nullptr, out))
          return;
      }
      identify_object(out);
      if (!object_.active)
        return;
      // The hand: approach templates on the other clusters (the forearm may be one of
      // them); the best fit is the hand.
      std::vector<Candidate> best_cs;
      std::size_t best_i = 0;
      int best_k = -1;
      for (std::size_t k = 0; k < clusters_.size() && k < 4; ++k) {
        if (static_cast<int>(k) == object_cluster_)
          continue;
        auto cs = run(approach_, static_cast<int>(k), nullptr, nullptr);
        const std::size_t b = best_of(cs);
        if (best_k < 0 || cs[b].score < best_cs[best_i].score) {
          best_cs = std::move(cs);
          best_i = b;
          best_k = static_cast<int>(k);
        }
      }
      if (best_k >= 0) {
        remember(hand_, approach_[best_i], best_cs[best_i].T_camera_model, false);
        out.tracks.push_back(
            make_track("hand", best_cs, best_i, clusters_[static_cast<std::size_t>(best_k)].id));
      }
      out.state = TrackState::searching;
      return;
    }
    // Apart: track both.
    // The hand is associated by its own points, so it may share the object's cluster (merged
    // while the interaction does not fit yet); only a new search avoids the object's cluster.
    const TrackState so = follow(object_, {object_.tpl}, "object", out);
    const int ko = out.tracks.empty() ? -1 : index_of(out.tracks.back().cluster);
    const TrackState sh = follow(hand_, approach_, "hand", out, hand_.active ? -1 : ko);
    if (so == TrackState::tracking && sh == TrackState::tracking)
      out.state = TrackState::tracking;
    else if (so == TrackState::empty && sh == TrackState::empty)
      out.state = TrackState::empty;
    else if (so == TrackState::lost || sh == TrackState::lost)
      out.state = TrackState::lost;
    else
      out.state = TrackState::searching;
  }

  [[nodiscard]] int index_of(int cluster_id) const {
    for (std::size_t k = 0; k < clusters_.size(); ++k) {
      if (clusters_[k].id == cluster_id)
        return static_cast<int>(k);
    }
    return -1;
  }

  void identify_object(FrameResult& out) {
    // The object templates against the clusters; the best fit by whole_score names the
    // object. Every candidate cluster (a frame holds few): the hand, the forearm and the
    // object may each be one.
    std::vector<int> ks;
    for (std::size_t k = 0; k < clusters_.size() && k < 4; ++k)
      ks.push_back(static_cast<int>(k));
    double best_score = std::numeric_limits<double>::infinity();
    std::vector<Candidate> best_cs;
    int best_k = -1;
    std::size_t best_i = 0;
    for (const int k : ks) {
      auto cs = run(objects_, k, nullptr, nullptr);
      for (std::size_t i = 0; i < cs.size(); ++i) {
        const double whole = whole_score(objects_[i], k, cs[i]);
        if (whole < best_score) {
          best_score = whole;
          best_cs = cs;
          best_k = k;
          best_i = i;
        }
      }
    }
    if (best_k < 0)
      return;
    remember(object_, objects_[best_i], best_cs[best_i].T_camera_model, false);
    object_cluster_ = best_k;
    out.tracks.push_back(
        make_track("object", best_cs, best_i, clusters_[static_cast<std::size_t>(best_k)].id));
  }

  bool try_interaction(int k, const Eigen::Isometry3d* hand_prior, FrameResult& out) {
    // With the object known, only the interactions that hold it.
    std::vector<std::size_t> tpls;
    for (const std::size_t t : interactions_) {
      if (!object_.active || set_.templates[t].object == set_.templates[object_.tpl].name)
        tpls.push_back(t);
    }
    if (tpls.empty())
      tpls = interactions_;
    auto cs = run(tpls, k, nullptr, hand_prior);
    if (cs.empty())
      return false;
    if (hand_prior != nullptr) {
      // Two more starts: the hand where it is, and the hand where the template would have it
      // around the object's track (the object's own fit is the better one while the hand
      // hides it, or the hand's while it still reaches); the best of all wins.
      for (std::size_t i = 0; i < tpls.size(); ++i) {
        keep_better(cs[i], refine(tpls[i], k, *hand_prior));
        if (object_.active) {
          const Eigen::Isometry3d around =
              predicted(object_) * set_.templates[tpls[i]].T_model_object.inverse();
          keep_better(cs[i], refine(tpls[i], k, around));
        }
      }
      set_probabilities(cs);
    }
    held_ = tpls;
    const std::size_t best = best_of(cs);
    if (!plausible(cs[best], nullptr, nullptr))
      return false;
    out.tracks.clear();
    hand_ = {};
    remember(hand_, tpls[best], cs[best].T_camera_model, false);
    out.tracks.push_back(make_track("hand", cs, best, clusters_[static_cast<std::size_t>(k)].id));
    interacting_ = true;  // the object's memory stays: it is refined from it while held
    out.state = TrackState::interaction;
    push_held_object(out);
    return true;
  }

  // The object's track from the interaction template's pose.
  void push_held_object(FrameResult& out) {
    const Track* h = out.track("hand");
    if (h == nullptr)
      return;
    const Template& t = set_.at(h->template_name);
    Track o;
    o.role = "object";
    o.template_name = t.object;
    o.T_camera_model = h->T_camera_model * t.T_model_object;
    o.rmse = h->rmse;
    o.score = h->score;
    o.fitness = h->fitness;
    o.cluster = h->cluster;
    // Refined by the object's own template on the same cluster: from its own track while it
    // has one (tracked before the hand closed on it), else from the held pose.
    const Template* ot = set_.find(t.object);
    const int k = index_of(h->cluster);
    if (ot != nullptr && k >= 0) {
      const auto oi = static_cast<std::size_t>(ot - set_.templates.data());
      // Two starts: the pose the held object has in the interaction template, and the
      // object's own track; the better fit wins.
      // A refinement that slides more than 3 cm off its start has left the object.
      const auto near = [](const Candidate& r, const Eigen::Isometry3d& start) {
        return (r.T_camera_model.translation() - start.translation()).norm() < 0.03;
      };
      Candidate c = refine(oi, k, o.T_camera_model);
      if (!near(c, o.T_camera_model))
        c = Candidate{};
      const bool own = object_.active && object_.tpl == oi;
      if (own) {
        const Eigen::Isometry3d start = predicted(object_);
        const Candidate d = refine(oi, k, start);
        if (near(d, start) && d.score < c.score)
          c = d;
      }
      if (plausible(c, nullptr, nullptr)) {
        o.T_camera_model = c.T_camera_model;
        o.rmse = c.rmse;
        o.score = c.score;
        o.fitness = c.fitness;
        remember(object_, oi, c.T_camera_model, own);
      } else {
        object_ = {};
      }
    }
    out.tracks.push_back(o);
  }

  TemplateSet set_;
  MatcherParams p_;
  bool grasping_ = false;
  std::vector<detail::PreparedTemplate> prepared_;
  std::vector<std::size_t> gestures_, approach_, objects_, interactions_;
  std::vector<std::size_t> held_;  // the interaction templates of the object held
  std::vector<detail::ClusterCloud> clusters_;
  std::vector<std::vector<Eigen::Vector3f>> spare_points_;  // buffers of past clusters
  std::vector<std::uint8_t> wanted_;
  std::vector<detail::ClusterCloud> all_;  // gather()'s clusters by label
  TrackMemory hand_, object_;
  int object_cluster_ = -1;
  bool interacting_ = false;
  int retry_in_ = 0;               // frames before a failed interaction search is tried again
  std::vector<double> scores_;     // smoothed()'s buffer
  bool crop_ = false;              // this frame's clusters may hold a hand before a body
  std::size_t cluster_count_ = 0;  // this frame's clusters, without their fronts
  bool geodesic_done_ = true;      // this frame's geodesic fronts made (or none wanted)
  int frame_ = 0;
};

}  // namespace handpose
