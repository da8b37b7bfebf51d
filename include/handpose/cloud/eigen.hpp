// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <concepts>
#include <cstddef>
#include <ranges>

#include <Eigen/Core>
#include <handpose/cloud/concept.hpp>

namespace handpose {

/// Any Eigen dense expression (Matrix, Map, Ref, Block, ...).
template <class M>
concept eigen_dense = std::derived_from<M, Eigen::DenseBase<M>>;

/// 3 x N Eigen matrices: a point per column (Matrix3Xf, Map<const Matrix3Xd>, m.leftCols(k),
/// and a fixed 3x3 matrix, read as three points). Zero-copy.
template <eigen_dense M>
requires(M::RowsAtCompileTime == 3) struct CloudTraits<M> {
  using scalar = typename M::Scalar;
  static std::size_t size(const M& m) { return static_cast<std::size_t>(m.cols()); }
  static auto point(const M& m, std::size_t i) { return m.col(static_cast<Eigen::Index>(i)); }
};

/// N x 3 Eigen matrices: a point per row (MatrixX3f, as libigl and Open3D's numpy bridge
/// use). Zero-copy. A MatrixXf is rejected on purpose: 3 x N and N x 3 would be a guess; wrap
/// its storage as Eigen::Map<const Eigen::Matrix3Xf>(m.data(), 3, m.cols()) instead.
template <eigen_dense M>
requires(M::ColsAtCompileTime == 3 &&
         M::RowsAtCompileTime == Eigen::Dynamic) struct CloudTraits<M> {
  using scalar = typename M::Scalar;
  static std::size_t size(const M& m) { return static_cast<std::size_t>(m.rows()); }
  static auto point(const M& m, std::size_t i) {
    return m.row(static_cast<Eigen::Index>(i)).transpose();
  }
};

/// A fixed-size Eigen 3- or 4-vector (x, y, z[, w]); w is ignored, never assumed to be 1.
template <class V>
concept eigen_point_vector = eigen_dense<V> && V::ColsAtCompileTime == 1 &&
                             (V::RowsAtCompileTime == 3 || V::RowsAtCompileTime == 4);

/// Random-access ranges of Eigen 3- or 4-vectors: std::vector<Eigen::Vector3f>,
/// std::vector<Eigen::Vector4d>, std::span<const Eigen::Vector3d>, ... Zero-copy.
template <class R>
requires std::ranges::random_access_range<const R> && std::ranges::sized_range<const R> &&
    eigen_point_vector<std::ranges::range_value_t<R>> &&(!eigen_dense<R>)struct CloudTraits<R> {
  using scalar = typename std::ranges::range_value_t<R>::Scalar;
  static std::size_t size(const R& r) { return static_cast<std::size_t>(std::ranges::size(r)); }
  static auto point(const R& r, std::size_t i) {
    return std::ranges::begin(r)[static_cast<std::ranges::range_difference_t<const R>>(i)]
        .template head<3>();
  }
};

}  // namespace handpose
