// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <cstdint>
#include <string_view>

namespace handpose {

/// Outcome of an algorithm on its data. Caller bugs (parameters out of their domain) throw
/// std::invalid_argument instead; a Status only describes the data.
enum class Status : std::uint8_t {
  ok,              ///< a result was computed
  too_few_points,  ///< fewer usable (finite, paired, corresponding) points than the method needs
  degenerate,      ///< the geometry does not determine the answer (coincident, collinear, ...)
};

/// Name of a status, for messages.
[[nodiscard]] constexpr std::string_view to_string(Status s) noexcept {
  switch (s) {
    case Status::ok:
      return "ok";
    case Status::too_few_points:
      return "too_few_points";
    case Status::degenerate:
      return "degenerate";
  }
  return "unknown";
}

}  // namespace handpose
