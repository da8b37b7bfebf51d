// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

// Where a search for the hand starts, from the cluster's shape alone: the hand lies at one end
// of the cluster's long axis (the arm, when the cluster has one, at the other), its palm facing
// the camera or away from it. Each named pose is placed at each end, facing either way, so
// that the fit starts near the answer without knowing it.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <handpose/model/hand_model.hpp>

namespace handpose {

/// Where a fit starts: a pose, where the hand is and its scale (a template's rigid pose and
/// its named pose, or the last frame's fit).
struct HandFitStart {
  HandPose pose;
  Eigen::Isometry3d T_camera_hand = Eigen::Isometry3d::Identity();
  double scale = 1.0;
};

namespace detail {

/// How far the posed hand reaches along its +y (towards the fingertips) from the palm's
/// centre [m, at the model's scale].
struct PoseReach {
  double forward = 0.0;
};
[[nodiscard]] inline PoseReach pose_reach(const HandModel& model, const HandPose& pose) {
  const auto k = model.joints(pose).keypoints();
  PoseReach r;
  for (const auto& p : k)
    r.forward = std::max(r.forward, p.y());
  const auto& d = model.dimensions();
  r.forward += d.finger_radius[1] * d.scale;
  return r;
}

/// The long axes to try: the principal axis, and the second when the cluster is nearly as
/// wide as it is long (a fist without its arm).
inline void long_axes(std::span<const Eigen::Vector3d> data, const Eigen::Vector3d& centre,
                      std::vector<Eigen::Vector3d>& axes) {
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const auto& p : data)
    C += (p - centre) * (p - centre).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(C);
  axes.clear();
  axes.push_back(eig.eigenvectors().col(2));
  if (eig.eigenvalues()(1) > 0.5 * eig.eigenvalues()(2))
    axes.push_back(eig.eigenvectors().col(1));
}

/// Appends each of `axes` turned by -turn and +turn [rad] about `sight` (a unit vector).
inline void turned_axes(const Eigen::Vector3d& sight, double turn,
                        std::vector<Eigen::Vector3d>& axes) {
  const std::size_t n = axes.size();
  for (std::size_t a = 0; a < n; ++a) {
    for (const double sign : {-1.0, 1.0})
      axes.push_back(Eigen::AngleAxisd(sign * turn, sight) * axes[a]);
  }
}

}  // namespace detail

/// How far the fitted hand can reach from its palm's centre [m]: the extended hand's farthest
/// keypoint and a fingertip's radius, at the largest scale the fit allows. The points within
/// this of a hand cluster's centre can be the hand's (a thin finger that clustering split off
/// at a depth gap is one).
[[nodiscard]] inline double hand_reach(const HandModel& model, double max_scale) {
  double far = 0.0;
  for (const auto& p : model.joints(HandPose{}).keypoints())
    far = std::max(far, p.norm());
  const auto& d = model.dimensions();
  return max_scale * (far + d.finger_radius[1] * d.scale);
}

/// The starts of a search over `data` (camera frame, the camera at the origin): every pose
/// of `poses`, at both ends of each long axis and of each axis turned by +-`turn` [rad] about
/// the line of sight (none when 0), palm towards the camera and away, at scale 1. With
/// `arm_exit` (where the cluster leaves the image: the arm comes in from there), only at the
/// end away from it.
inline void search_starts(std::span<const Eigen::Vector3d> data, const HandModel& model,
                          std::span<const HandPose> poses, std::vector<HandFitStart>& out,
                          const std::optional<Eigen::Vector3d>& arm_exit = std::nullopt,
                          double turn = 0.0) {
  out.clear();
  if (data.empty())
    return;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& p : data)
    centre += p;
  centre /= static_cast<double>(data.size());
  std::vector<Eigen::Vector3d> axes;
  detail::long_axes(data, centre, axes);
  if (turn > 0.0)
    detail::turned_axes(centre.normalized(), turn, axes);
  const HandDimensions& d = model.dimensions();
  for (const Eigen::Vector3d& axis : axes) {
    for (const double end : {1.0, -1.0}) {
      const Eigen::Vector3d y = end * axis;
      if (arm_exit && (*arm_exit - centre).dot(y) > 0.0)
        continue;
      double reach = -1e300;
      for (const auto& p : data)
        reach = std::max(reach, (p - centre).dot(y));
      // The palm faces the camera (+z towards it) or away; z is made normal to the axis.
      Eigen::Vector3d towards = -centre.normalized();
      towards -= y * towards.dot(y);
      if (towards.squaredNorm() < 1e-12)
        continue;
      towards.normalize();
      for (const double facing : {1.0, -1.0}) {
        const Eigen::Vector3d z = facing * towards;
        Eigen::Matrix3d R;
        R.col(0) = y.cross(z);
        R.col(1) = y;
        R.col(2) = z;
        for (const HandPose& pose : poses) {
          const detail::PoseReach r = detail::pose_reach(model, pose);
          // The fingertips at the cluster's end; the palm's centre half a palm behind the
          // surface the camera sees.
          Eigen::Vector3d t = centre + y * (reach - r.forward);
          t += t.normalized() * (d.palm_thickness * d.scale / 2);
          HandFitStart s;
          s.pose = pose;
          s.T_camera_hand.linear() = R;
          s.T_camera_hand.translation() = t;
          out.push_back(s);
        }
      }
    }
  }
}

}  // namespace handpose
