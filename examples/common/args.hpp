// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// The examples' command-line numbers: parsed as what they are (std::from_chars), whole, finite
// and within their domain, or refused with a message naming the option.
#pragma once

#include <charconv>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>

namespace handpose::examples {

/// `v` as a whole number in [lo, hi], all of it read.
/// @throws std::invalid_argument naming `flag`, the domain and the value
template <class Int>
[[nodiscard]] Int parse_integer(const std::string& flag, const std::string& v, Int lo, Int hi) {
  Int out{};
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), out);
  const bool negative = !v.empty() && v[0] == '-' && lo >= 0;  // from_chars reads no sign
  if (ec == std::errc::result_out_of_range || negative ||
      (ec == std::errc() && (out < lo || out > hi)))
    throw std::invalid_argument(flag + " must lie within " + std::to_string(lo) + "-" +
                                std::to_string(hi) + ", not '" + v + "'");
  if (ec != std::errc() || end != v.data() + v.size() || v.empty())
    throw std::invalid_argument(flag + " needs a whole number, not '" + v + "'");
  return out;
}

/// `v` as a finite number in [lo, hi], all of it read.
/// @throws std::invalid_argument naming `flag`, the domain and the value
[[nodiscard]] inline double parse_number(const std::string& flag, const std::string& v, double lo,
                                         double hi) {
  double out = 0.0;
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), out);
  if (ec == std::errc::invalid_argument || end != v.data() + v.size() || v.empty())
    throw std::invalid_argument(flag + " needs a number, not '" + v + "'");
  if (ec == std::errc::result_out_of_range || !std::isfinite(out) || out < lo || out > hi) {
    std::ostringstream msg;
    msg << flag << " must lie within " << lo << " and " << hi << ", not '" << v << "'";
    throw std::invalid_argument(msg.str());
  }
  return out;
}

}  // namespace handpose::examples
