// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

/// The articulated fit of the 26-DoF hand (HandFitter) and the gestures read from the fitted
/// fingers' states.

#include <handpose/fitting/depth_image.hpp>
#include <handpose/fitting/fit_params.hpp>
#include <handpose/fitting/fit_energy.hpp>
#include <handpose/fitting/fit_parts.hpp>
#include <handpose/fitting/hand_search.hpp>
#include <handpose/fitting/hand_fitter.hpp>
#include <handpose/fitting/finger_states.hpp>
