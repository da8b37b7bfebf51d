// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

/// Module header: the 26-DoF kinematic hand (HandModel, HandPose, JointLimits,
/// HandDimensions, Handedness), its joints and 21 keypoints (HandJoints), its surface
/// (HandPart) and the named poses.
#include <handpose/model/hand_model.hpp>
#include <handpose/model/hand_pose.hpp>
