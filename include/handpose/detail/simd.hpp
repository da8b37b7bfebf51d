// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// The vector types of the library's hand-vectorised loops (GCC and Clang vector extensions:
// SSE2 or NEON for 4 lanes, AVX2 for 8), defined once. Not API.

#include <cstdint>

#if !defined(__GNUC__) && !defined(__clang__)
#error "handpose needs GCC or Clang (vector extensions, detail/simd.hpp)"
#endif

namespace handpose::detail::simd {

using f4 = float __attribute__((vector_size(16)));          ///< 4 float lanes
using i4 = std::int32_t __attribute__((vector_size(16)));   ///< 4 int32 lanes (masks)
using u4 = std::uint32_t __attribute__((vector_size(16)));  ///< 4 uint32 lanes
using f8 = float __attribute__((vector_size(32)));          ///< 8 float lanes
using i8 = std::int32_t __attribute__((vector_size(32)));   ///< 8 int32 lanes (masks)

}  // namespace handpose::detail::simd
