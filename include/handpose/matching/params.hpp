// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// PoseMatcher's parameters.

#include <cstdint>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include <handpose/matching/scorer.hpp>
#include <handpose/registration/icp.hpp>
#include <handpose/registration/stochastic_icp.hpp>

namespace handpose {

/// Which of the paper's algorithms runs.
enum class MatchMode : std::uint8_t {
  automatic,  ///< grasping when the template set holds object templates, else gestures
  gestures,   ///< Algorithm 2: static gestures
  grasping,   ///< Algorithm 3: hand and object, apart then in contact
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

}  // namespace handpose
