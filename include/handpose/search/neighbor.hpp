// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <cstdint>
#include <limits>

namespace handpose {

/// One search result.
struct Neighbor {
  std::uint32_t index = std::numeric_limits<std::uint32_t>::max();    ///< index into the cloud
  double squared_distance = std::numeric_limits<double>::infinity();  ///< [m^2]

  friend bool operator==(const Neighbor&, const Neighbor&) = default;
};

}  // namespace handpose
