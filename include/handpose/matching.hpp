// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

/// Module header: TemplateSet, PoseMatcher (the paper's Algorithms 2 and 3 as a state machine,
/// with a tracking module) and HandPoseEstimator (the whole-frame pipeline).
#include <handpose/core/template_set.hpp>
#include <handpose/matching/estimator.hpp>
#include <handpose/matching/matcher.hpp>
