// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

// The vectorised scan of NnGrid (nn_grid.hpp): the nearest of a run of points to a query,
// in 4 or 8 float lanes (NnGrid compiles its 8-lane search for AVX2, chosen at run time on
// baseline x86-64).

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include <handpose/detail/simd.hpp>

// x86-64 builds for the baseline ISA also carry an AVX2 search, chosen at run time.
#if !defined(HANDPOSE_NN_GRID_DISPATCH)
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(__AVX2__)
#define HANDPOSE_NN_GRID_DISPATCH 1
#else
#define HANDPOSE_NN_GRID_DISPATCH 0
#endif
#endif

namespace handpose::detail {

// W float lanes and their masks (detail/simd.hpp).
template <int W>
struct NnGridLanes;
template <>
struct NnGridLanes<4> {
  using f = simd::f4;
  using i = simd::i4;
};
template <>
struct NnGridLanes<8> {
  using f = simd::f8;
  using i = simd::i8;
};

/// Points by slot, structure of arrays, ending in far sentinels (NnGrid keeps two: by block
/// and by cell).
struct NnSlots {
  std::vector<float> xs, ys, zs;
  std::vector<std::uint32_t> ids;  // cloud index
  void clear() {
    xs.clear();
    ys.clear();
    zs.clear();
    ids.clear();
  }
  [[nodiscard]] std::size_t capacity_bytes() const noexcept {
    return (xs.capacity() + ys.capacity() + zs.capacity()) * sizeof(float) +
           ids.capacity() * sizeof(std::uint32_t);
  }
};

/// out = v with its lanes in the order I... (GCC before 12 lacks __builtin_shufflevector).
template <int... I, class V>
[[gnu::always_inline]] inline void shuffled(const V& v, V& out) {
#if defined(__clang__) || (defined(__GNUC__) && __GNUC__ >= 12)
  out = __builtin_shufflevector(v, v, I...);
#else
  using Mask = typename NnGridLanes<static_cast<int>(sizeof(V) / 4)>::i;
  out = __builtin_shuffle(v, Mask{I...});
#endif
}

/// Sets every lane of v to the minimum of its lanes (float or int32 lanes, 4 or 8 of them).
/// In place: a vector passed by value would change the ABI of this baseline-ISA function.
template <class V>
[[gnu::always_inline]] inline void lanes_min(V& v) {
  constexpr std::size_t lanes = sizeof(V) / 4;
  static_assert(lanes == 4 || lanes == 8);
  V b;
  const auto take_min = [&v, &b] {
    const auto lt = b < v;
    using M = decltype(lt);
    v = reinterpret_cast<V>((reinterpret_cast<const M&>(b) & lt) |
                            (reinterpret_cast<const M&>(v) & ~lt));
  };
  if constexpr (lanes == 8) {
    shuffled<4, 5, 6, 7, 0, 1, 2, 3>(v, b);
    take_min();
    shuffled<2, 3, 0, 1, 6, 7, 4, 5>(v, b);
    take_min();
    shuffled<1, 0, 3, 2, 5, 4, 7, 6>(v, b);
    take_min();
  } else {
    shuffled<2, 3, 0, 1>(v, b);
    take_min();
    shuffled<1, 0, 3, 2>(v, b);
    take_min();
  }
}

/// Whether any lane of the mask v is set (its lanes OR-ed as 64-bit words: no movemask in the
/// vector extensions).
template <class V>
[[gnu::always_inline]] inline bool any_lane(const V& v) {
  std::uint64_t w[sizeof(V) / 8];
  std::memcpy(w, &v, sizeof w);
  std::uint64_t any = 0;
  for (const std::uint64_t x : w)
    any |= x;
  return any != 0;
}

/// Scans slots [first, last) of `s` `A W` at a time (W lanes, A accumulators: two for long
/// runs, one for short ones) for the point nearest to q (grid-local) strictly closer than
/// best_d2. Reading past `last` is harmless: those are real points, and a real point can only
/// be a correct, closer candidate; the arrays end with far sentinels. The index is looked for
/// only at the end, from the lane minima; ties go to the lowest slot. On success best_d2 is
/// the new bound and `found` its slot.
template <int W, int A, class Query>
[[gnu::always_inline]] inline bool nn_scan_lanes(const NnSlots& s, const Query& q,
                                                 std::uint32_t first, std::uint32_t last,
                                                 float& best_d2, std::size_t& found) {
  using vf = typename NnGridLanes<W>::f;
  using vi = typename NnGridLanes<W>::i;
  static constexpr std::int32_t iota[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
  vi lane;
  std::memcpy(&lane, iota, sizeof lane);
  const vf qx = vf{} + q.x;  // broadcasts
  const vf qy = vf{} + q.y;
  const vf qz = vf{} + q.z;
  static_assert(A == 1 || A == 2);
  vf vmin[A];
  vi slot[A];
  vi cur[A];
  for (int h = 0; h < A; ++h) {
    vmin[h] = vf{} + best_d2;
    slot[h] = vi{} - 1;
    cur[h] = lane + static_cast<std::int32_t>(first + static_cast<std::uint32_t>(h * W));
  }
  const vi step = vi{} + A * W;
  for (std::uint32_t a = first; a < last; a += A * W) {
    for (int h = 0; h < A; ++h) {
      vf x, y, z;
      std::memcpy(&x, s.xs.data() + a + static_cast<std::uint32_t>(h * W), sizeof x);
      std::memcpy(&y, s.ys.data() + a + static_cast<std::uint32_t>(h * W), sizeof y);
      std::memcpy(&z, s.zs.data() + a + static_cast<std::uint32_t>(h * W), sizeof z);
      x -= qx;
      y -= qy;
      z -= qz;
      const vf d2 = x * x + y * y + z * z;
      const vi lt = d2 < vmin[h];  // all ones where closer
      vmin[h] = reinterpret_cast<vf>((reinterpret_cast<vi>(d2) & lt) |
                                     (reinterpret_cast<vi>(vmin[h]) & ~lt));
      slot[h] = (cur[h] & lt) | (slot[h] & ~lt);
      cur[h] += step;
    }
  }
  // A lane that found nothing still holds the bound: most scans find nothing closer than the
  // point ICP matched last time, and end here, before any reduction across lanes.
  const vf bound = vf{} + best_d2;
  vi closer = vmin[0] < bound;
  for (int h = 1; h < A; ++h)
    closer |= vmin[h] < bound;
  if (!any_lane(closer))
    return false;
  // The lane minima, reduced in registers (a scalar pass over the lanes, with a branch
  // each, cost a third of the scan); ties go to the lowest slot.
  vf m = vmin[0];
  vi sl = slot[0];
  for (int h = 1; h < A; ++h) {
    const vi take = (vmin[h] < m) | ((vmin[h] == m) & (slot[h] < sl));
    m = reinterpret_cast<vf>((reinterpret_cast<vi>(vmin[h]) & take) |
                             (reinterpret_cast<vi>(m) & ~take));
    sl = (slot[h] & take) | (sl & ~take);
  }
  vf all = m;
  lanes_min(all);
  const vi at = m == all;
  vi lowest = (sl & at) | ((vi{} + std::numeric_limits<std::int32_t>::max()) & ~at);
  lanes_min(lowest);
  found = static_cast<std::size_t>(lowest[0]);
  best_d2 = all[0];
  return true;
}

}  // namespace handpose::detail
