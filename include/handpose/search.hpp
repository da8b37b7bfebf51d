// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

/// Module header: exact nearest-neighbour search (KdTree, Neighbor).
#include <handpose/cloud.hpp>
#include <handpose/search/kdtree.hpp>
#include <handpose/search/neighbor.hpp>
