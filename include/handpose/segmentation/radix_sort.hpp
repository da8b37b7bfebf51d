// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace handpose::detail {

/// Stable LSD radix sort of (key, value) pairs by key, 11 bits a pass, only as many passes as
/// the largest key needs.
/// k2 and v2 are scratch (their capacity is reused).
inline void radix_sort(std::vector<std::uint64_t>& keys, std::vector<std::uint32_t>& values,
                       std::vector<std::uint64_t>& k2, std::vector<std::uint32_t>& v2) {
  const std::size_t n = keys.size();
  std::uint64_t max_key = 0;
  for (const std::uint64_t k : keys)
    max_key = std::max(max_key, k);
  k2.resize(n);
  v2.resize(n);
  constexpr int bits = 11;
  constexpr std::size_t buckets = std::size_t{1} << bits;
  std::array<std::uint32_t, buckets> count{};
  for (int shift = 0; shift < 64 && (max_key >> shift) != 0; shift += bits) {
    std::fill(count.begin(), count.end(), 0u);
    for (const std::uint64_t k : keys)
      ++count[(k >> shift) & (buckets - 1)];
    std::uint32_t sum = 0;
    for (auto& c : count) {
      const std::uint32_t t = c;
      c = sum;
      sum += t;
    }
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t at = count[(keys[i] >> shift) & (buckets - 1)]++;
      k2[at] = keys[i];
      v2[at] = values[i];
    }
    keys.swap(k2);
    values.swap(v2);
  }
}

}  // namespace handpose::detail
