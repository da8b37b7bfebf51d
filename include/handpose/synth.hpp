// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

/// Module header (namespace handpose::synth): the 26-DoF primitive hand (HandModel,
/// HandPose::named), the ball and the bottle, a virtual Kinect v1 (DepthCamera with its
/// SensorModel), the template set (make_templates) and scripted sequences with ground truth
/// (make_sequence). Pure computation: no I/O.
#include <handpose/core/template_set.hpp>
#include <handpose/synth/camera.hpp>
#include <handpose/synth/hand.hpp>
#include <handpose/synth/objects.hpp>
#include <handpose/synth/population.hpp>
#include <handpose/synth/primitives.hpp>
#include <handpose/synth/sequences.hpp>
#include <handpose/synth/templates.hpp>
