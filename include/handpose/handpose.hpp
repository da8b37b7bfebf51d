// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

/// Umbrella header: everything public. Prefer the module headers in real code.
#include <handpose/cloud.hpp>
#include <handpose/core/random.hpp>
#include <handpose/core/status.hpp>
#include <handpose/core/version.hpp>
#include <handpose/registration.hpp>
#include <handpose/search.hpp>
#include <handpose/segmentation.hpp>
#include <handpose/synth.hpp>
#include <handpose/model.hpp>
#include <handpose/fitting.hpp>
#include <handpose/matching.hpp>
