// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <utility>
#include <vector>

#include <handpose/detail/simd.hpp>

namespace handpose::detail {

/// Disjoint sets over slots, with path halving; the root of a set is its smallest slot.
class DisjointSets {
 public:
  DisjointSets() = default;
  explicit DisjointSets(std::size_t n) { reset(n); }
  /// n singletons, reusing the memory.
  void reset(std::size_t n) {
    reset(n, [](std::size_t) { return true; });
  }
  std::uint32_t find(std::uint32_t a) {
    while (parent_[a] != a) {
      parent_[a] = parent_[parent_[a]];
      a = parent_[a];
    }
    return a;
  }
  /// n slots, member(i) of them singletons, the others absent (never in a set).
  template <class Member>
  void reset(std::size_t n, const Member& member) {
    parent_.resize(n + lanes);  // absent past the end: whole quads can be read
    for (std::size_t i = 0; i < n; ++i)
      parent_[i] = member(i) ? static_cast<std::uint32_t>(i) : absent;
    std::fill(parent_.begin() + static_cast<std::ptrdiff_t>(n), parent_.end(), absent);
  }
  /// Whether a is a member not in the set whose root is `root`: one load decides when a is
  /// absent or hangs from the root directly.
  bool apart(std::uint32_t a, std::uint32_t root) {
    const std::uint32_t p = parent_[a];
    return p != root && p != absent && find(a) != root;
  }
  /// Calls f(a) for every a in [first, last) apart from `root` (see apart()), in order, four
  /// slots a time: a quad whose slots are all absent or hang from the root directly costs one
  /// test. f may unite sets; it returns the root the slots after a are tested against.
  template <class F>
  void for_each_apart(std::uint32_t first, std::uint32_t last, std::uint32_t root, F&& f) {
    using u4 = simd::u4;
    for (std::uint32_t a = first; a < last; a += lanes) {
      u4 p;
      std::memcpy(&p, parent_.data() + a, sizeof p);
      const auto skip = (p == root) | (p == absent) |
                        ((u4{} + a) + u4{0, 1, 2, 3} >= (u4{} + last));  // lanes past last
      std::uint64_t halves[2];
      std::memcpy(halves, &skip, sizeof halves);
      if ((halves[0] & halves[1]) == ~std::uint64_t{0})
        continue;
      for (std::uint32_t b = a; b < std::min(a + lanes, last); ++b) {
        if (apart(b, root))
          root = f(b);
      }
    }
  }
  void unite(std::uint32_t a, std::uint32_t b) {
    a = find(a);
    b = find(b);
    if (a == b)
      return;
    if (b < a)
      std::swap(a, b);
    parent_[b] = a;
  }

 private:
  static constexpr std::uint32_t absent = std::numeric_limits<std::uint32_t>::max();
  static constexpr std::uint32_t lanes = 4;
  std::vector<std::uint32_t> parent_;
};

}  // namespace handpose::detail
