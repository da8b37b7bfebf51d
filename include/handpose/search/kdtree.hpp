// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <nanoflann.hpp>
#include <handpose/cloud/concept.hpp>
#include <handpose/detail/nanoflann_compat.hpp>
#include <handpose/search/neighbor.hpp>

namespace handpose {

struct KdTreeParams {
  std::size_t max_leaf_size = 10;  ///< points per leaf; 10 is nanoflann's default
  void validate() const {
    if (max_leaf_size == 0)
      throw std::invalid_argument("KdTreeParams: max_leaf_size must be > 0");
  }
};

/// Exact nearest-neighbour search over the finite points of a cloud (nanoflann inside, 1.4 and
/// >= 1.5; no nanoflann type appears in this interface).
///
/// The tree does not copy points: it keeps a pointer to `cloud` and one std::uint32_t per
/// indexed point. The cloud must outlive the tree and must not change while the tree exists.
/// Non-finite points are never indexed nor returned; a non-finite query finds nothing.
/// Every index it returns is an index into `cloud` (also when built over an index subset).
///
/// Threading: construction is single-threaded; nearest/knn/radius are const and may be called
/// concurrently from several threads, each with its own output buffer. The index itself is
/// built by the first query (once, under std::call_once), so construction is O(n) and cheap.
/// Class invariant: indices() is ascending and holds only finite points of cloud().
template <point_cloud Cloud>
class KdTree {
 public:
  using cloud_type = Cloud;
  using scalar = scalar_of<Cloud>;

  /// Indexes every finite point of `cloud`.
  explicit KdTree(const Cloud& cloud, const KdTreeParams& params = {})
      : impl_(make_impl(cloud, all_finite(cloud), params)) {}

  /// Indexes the finite points of cloud[indices] (duplicates collapse). Throws
  /// std::invalid_argument when an index is out of range.
  KdTree(const Cloud& cloud, std::span<const std::uint32_t> indices,
         const KdTreeParams& params = {})
      : impl_(make_impl(cloud, finite_of(cloud, indices), params)) {}

  KdTree(const Cloud&&, const KdTreeParams& = {}) = delete;  // would dangle
  KdTree(const Cloud&&, std::span<const std::uint32_t>, const KdTreeParams& = {}) = delete;

  /// The cloud the tree was built on.
  [[nodiscard]] const Cloud& cloud() const noexcept { return *impl_->adaptor.cloud; }
  /// Ascending indices (into cloud()) of the indexed points.
  [[nodiscard]] std::span<const std::uint32_t> indices() const noexcept { return impl_->ids; }
  /// Number of indexed (finite) points.
  [[nodiscard]] std::size_t indexed_count() const noexcept { return impl_->ids.size(); }
  [[nodiscard]] bool empty() const noexcept { return impl_->ids.empty(); }

  /// The nearest indexed point, or nothing for an empty tree or a non-finite query.
  template <class Derived>
  [[nodiscard]] std::optional<Neighbor> nearest(const Eigen::MatrixBase<Derived>& query) const {
    const auto q = to_query(query);
    if (!q || empty())
      return std::nullopt;
    std::uint32_t idx = 0;
    scalar dist = 0;
    nanoflann::KNNResultSet<scalar, std::uint32_t, std::size_t> result(1);
    result.init(&idx, &dist);
    impl_->index().findNeighbors(result, q->data(), detail::nanoflann_search_params());
    if (result.size() == 0)
      return std::nullopt;
    const std::uint32_t id = impl_->ids[idx];
    return Neighbor{id, squared_distance_to(*q, id)};
  }

  /// The nearest indexed point at a distance <= max_distance [m], or nothing.
  template <class Derived>
  [[nodiscard]] std::optional<Neighbor> nearest(const Eigen::MatrixBase<Derived>& query,
                                                double max_distance) const {
    if (!(max_distance >= 0.0)) {
      throw std::invalid_argument("KdTree::nearest: max_distance must be >= 0");
    }
    const auto q = to_query(query);
    if (!q || empty())
      return std::nullopt;
    detail::BoundedNearest<scalar> result(inflated_squared(max_distance));
    impl_->index().findNeighbors(result, q->data(), detail::nanoflann_search_params());
    if (result.empty())
      return std::nullopt;
    const std::uint32_t id = impl_->ids[result.index()];
    const double d2 = squared_distance_to(*q, id);
    if (!(d2 <= max_distance * max_distance))
      return std::nullopt;
    return Neighbor{id, d2};
  }

  /// The min(out.size(), indexed_count()) nearest points, sorted by (squared_distance, index),
  /// written to `out`. Returns how many were written. The search runs in the cloud's scalar;
  /// reported distances are recomputed in double.
  template <class Derived>
  std::size_t knn(const Eigen::MatrixBase<Derived>& query, std::span<Neighbor> out) const {
    const auto q = to_query(query);
    const std::size_t k = std::min(out.size(), indexed_count());
    if (!q || k == 0)
      return 0;
    // nanoflann's result arrays: on the stack for the k of everyday use, else on the heap.
    constexpr std::size_t stack_k = 64;
    std::array<std::uint32_t, stack_k> idx_small;
    std::array<scalar, stack_k> dist_small;
    std::vector<std::uint32_t> idx_large;
    std::vector<scalar> dist_large;
    if (k > stack_k) {
      idx_large.resize(k);
      dist_large.resize(k);
    }
    std::uint32_t* const idx = k > stack_k ? idx_large.data() : idx_small.data();
    scalar* const dist = k > stack_k ? dist_large.data() : dist_small.data();
    nanoflann::KNNResultSet<scalar, std::uint32_t, std::size_t> result(k);
    result.init(idx, dist);
    impl_->index().findNeighbors(result, q->data(), detail::nanoflann_search_params());
    const std::size_t found = result.size();
    for (std::size_t j = 0; j < found; ++j) {
      const std::uint32_t id = impl_->ids[idx[j]];
      out[j] = Neighbor{id, squared_distance_to(*q, id)};  // reported in double
    }
    std::sort(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(found), closer);
    return found;
  }

  /// Every indexed point at a distance <= radius [m] (a distance, not squared), sorted by
  /// (squared_distance, index). Clears `out` first and reuses its capacity.
  template <class Derived>
  void radius(const Eigen::MatrixBase<Derived>& query, double radius,
              std::vector<Neighbor>& out) const {
    if (!(radius >= 0.0))
      throw std::invalid_argument("KdTree::radius: radius must be >= 0");
    out.clear();
    const auto q = to_query(query);
    if (!q || empty())
      return;
    // Collected into `out` as (slot, distance in the tree's scalar), then made (index, double
    // distance) in place: no buffer of its own.
    detail::CollectWithin<scalar, Neighbor> result(inflated_squared(radius), out);
    impl_->index().findNeighbors(result, q->data(), detail::nanoflann_search_params());
    const double r2 = radius * radius;
    std::size_t kept = 0;
    for (const Neighbor& found : out) {
      const std::uint32_t id = impl_->ids[found.index];
      const double d2 = squared_distance_to(*q, id);
      if (d2 <= r2)
        out[kept++] = Neighbor{id, d2};
    }
    out.resize(kept);
    std::sort(out.begin(), out.end(), closer);
  }

 private:
  struct Adaptor {  // nanoflann's dataset-adaptor hooks
    const Cloud* cloud;
    const std::vector<std::uint32_t>* ids;
    bool identity;  // ids == 0, 1, ..., n-1 (no hole, no subset): skip the indirection
    [[nodiscard]] std::size_t kdtree_get_point_count() const { return ids->size(); }
    [[nodiscard]] scalar kdtree_get_pt(std::size_t i, std::size_t dim) const {
      const std::size_t id = identity ? i : (*ids)[i];
      return point_at(*cloud, id)(static_cast<Eigen::Index>(dim));
    }
    template <class Bbox>
    bool kdtree_get_bbox(Bbox&) const {
      return false;
    }
  };
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<
      nanoflann::L2_Simple_Adaptor<scalar, Adaptor, scalar, std::uint32_t>, Adaptor, 3,
      std::uint32_t>;

  // On the heap so that KdTree moves cheaply: nanoflann's index keeps a reference to the
  // adaptor, which must not move.
  // The nanoflann index is built on the first query that needs it (thread-safe): ICP answers
  // its queries from its own correspondence grid, so a tree made only for icp() never pays
  // for an index it does not use.
  struct Impl {
    Impl(const Cloud& c, std::vector<std::uint32_t>&& finite, const KdTreeParams& p)
        : ids(std::move(finite)),
          adaptor{&c, &ids, ids.empty() || ids.back() + 1 == ids.size()},
          tree(3, adaptor,
               nanoflann::KDTreeSingleIndexAdaptorParams(
                   p.max_leaf_size,
                   nanoflann::KDTreeSingleIndexAdaptorFlags::SkipInitialBuildIndex)) {}
    const Tree& index() {
      std::call_once(built, [this] { tree.buildIndex(); });
      return tree;
    }
    std::vector<std::uint32_t> ids;
    Adaptor adaptor;
    Tree tree;
    std::once_flag built;
  };

  static bool closer(const Neighbor& a, const Neighbor& b) {
    return a.squared_distance < b.squared_distance ||
           (a.squared_distance == b.squared_distance && a.index < b.index);
  }

  static std::unique_ptr<Impl> make_impl(const Cloud& cloud, std::vector<std::uint32_t>&& ids,
                                         const KdTreeParams& params) {
    params.validate();
    return std::make_unique<Impl>(cloud, std::move(ids), params);
  }

  static std::vector<std::uint32_t> all_finite(const Cloud& cloud) {
    const std::size_t n = point_count(cloud);
    if (n > std::numeric_limits<std::uint32_t>::max()) {
      throw std::invalid_argument("KdTree: clouds of more than 2^32 - 1 points are not supported");
    }
    std::vector<std::uint32_t> ids;
    ids.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
      if (is_finite_point(point_at(cloud, i)))
        ids.push_back(static_cast<std::uint32_t>(i));
    }
    return ids;
  }

  static std::vector<std::uint32_t> finite_of(const Cloud& cloud,
                                              std::span<const std::uint32_t> indices) {
    const std::size_t n = point_count(cloud);
    std::vector<std::uint32_t> ids;
    ids.reserve(indices.size());
    for (const std::uint32_t i : indices) {
      if (i >= n) {
        throw std::invalid_argument("KdTree: index " + std::to_string(i) +
                                    " is out of range for a cloud of " + std::to_string(n) +
                                    " points");
      }
      if (is_finite_point(point_at(cloud, i)))
        ids.push_back(i);
    }
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    return ids;
  }

  // A query in the tree's scalar (for nanoflann) and in double (for reported distances).
  struct Query {
    std::array<scalar, 3> a;
    Eigen::Vector3d d;
    [[nodiscard]] const scalar* data() const { return a.data(); }
  };

  template <class Derived>
  static std::optional<Query> to_query(const Eigen::MatrixBase<Derived>& q) {
    static_assert(Derived::SizeAtCompileTime == 3 || Derived::SizeAtCompileTime == Eigen::Dynamic,
                  "KdTree: a query is a 3-vector");
    const Eigen::Vector3d d(static_cast<double>(q(0)), static_cast<double>(q(1)),
                            static_cast<double>(q(2)));
    const Query out{
        {static_cast<scalar>(d.x()), static_cast<scalar>(d.y()), static_cast<scalar>(d.z())}, d};
    if (!is_finite_point(out.a))
      return std::nullopt;
    return out;
  }

  // A squared bound a little above r^2 in the tree's scalar, so that nanoflann's strict
  // comparison never drops a point at distance exactly r; callers filter exactly in double.
  static scalar inflated_squared(double r) {
    const double r2 = r * r;
    const double slack = 8.0 * static_cast<double>(std::numeric_limits<scalar>::epsilon());
    const double b = r2 * (1.0 + slack) + std::numeric_limits<scalar>::min();
    return b > static_cast<double>(std::numeric_limits<scalar>::max())
               ? std::numeric_limits<scalar>::infinity()
               : static_cast<scalar>(b);
  }

  [[nodiscard]] double squared_distance_to(const Query& q, std::uint32_t id) const {
    return (point3d(cloud(), id) - q.d).squaredNorm();
  }

  std::unique_ptr<Impl> impl_;
};

}  // namespace handpose
