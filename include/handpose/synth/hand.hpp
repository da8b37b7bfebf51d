// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

// The simulator's hand: the kinematic hand of model/ (here under the names synth has always
// used) made of primitives to render, and the canonical view.

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <handpose/model/hand_model.hpp>
#include <handpose/model/hand_pose.hpp>
#include <handpose/synth/primitives.hpp>

namespace handpose::synth {

using handpose::Dof;
using handpose::dof_count;
using handpose::dof_name;
using handpose::HandDimensions;
using handpose::Handedness;
using handpose::HandJoints;
using handpose::HandModel;
using handpose::HandPart;
using handpose::HandPose;
using handpose::JointLimits;

/// The hand's surface (HandModel::surface) as primitives in the hand frame, labelled hand (and
/// the forearm arm); the pose is clamped into the limits first.
[[nodiscard]] inline Scene hand_primitives(const HandModel& model, const HandPose& pose,
                                           bool with_forearm = true) {
  Scene out;
  for (const HandPart& p : model.surface(pose, with_forearm)) {
    const Label label = p.forearm ? Label::arm : Label::hand;
    switch (p.shape) {
      case HandPart::Shape::box:
        out.add(Primitive::box(p.a, Eigen::Matrix3d::Identity(), p.half, label));
        break;
      case HandPart::Shape::capsule:
        out.add(Primitive::capsule(p.a, p.b, p.radius, label));
        break;
      case HandPart::Shape::ellipsoid:
        out.add(Primitive::ellipsoid(p.a, Eigen::Matrix3d::Identity(), p.half, label));
        break;
    }
  }
  return out;
}

/// The canonical view: the hand `distance` metres in front of the camera, palm facing it,
/// fingers up (the paper's template viewpoint, 1.8 m).
[[nodiscard]] inline Eigen::Isometry3d canonical_view(double distance = 1.8) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  T.translation() = Eigen::Vector3d(0.0, 0.0, distance);
  return T;
}

}  // namespace handpose::synth
