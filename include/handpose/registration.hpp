// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

/// Module header: estimate_rigid (Kabsch/Umeyama), icp, stochastic_icp, rmse,
/// model_probabilities.
#include <handpose/cloud.hpp>
#include <handpose/registration/icp.hpp>
#include <handpose/registration/rigid.hpp>
#include <handpose/registration/stochastic_icp.hpp>
#include <handpose/search.hpp>
