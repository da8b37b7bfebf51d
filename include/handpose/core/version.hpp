// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

/// The one source of the library version; CMakeLists.txt parses it.
#define HANDPOSE_VERSION_MAJOR 0
#define HANDPOSE_VERSION_MINOR 1
#define HANDPOSE_VERSION_PATCH 0
#define HANDPOSE_VERSION \
  (HANDPOSE_VERSION_MAJOR * 10000 + HANDPOSE_VERSION_MINOR * 100 + HANDPOSE_VERSION_PATCH)
