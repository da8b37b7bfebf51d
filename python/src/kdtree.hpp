// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// handpose.KdTree: the library's kd-tree over a caller's array, read in place.
#include <cmath>
#include <cstdint>
#include <limits>
#include <variant>
#include <vector>

#include <handpose/search/kdtree.hpp>

#include "arrays.hpp"

namespace handpose::python {

using Tree = std::variant<KdTree<StridedPoints<float>>, KdTree<StridedPoints<double>>>;

/// A kd-tree over the caller's array, which it keeps alive and reads in place. It never moves
/// (no copy, no move), so the tree's reference to `points_.view` holds.
class PyKdTree {
 public:
  PyKdTree(const py::handle& points, std::size_t max_leaf_size)
      : points_(points_of(points, "points")),
        tree_(make_tree(points_.view, KdTreeParams{.max_leaf_size = max_leaf_size})) {}
  PyKdTree(const PyKdTree&) = delete;
  PyKdTree& operator=(const PyKdTree&) = delete;

  /// Per query: the nearest point's index (-1: none) and its squared distance [m^2].
  py::tuple nearest(const py::handle& queries, double max_distance) const {
    const Points q = points_of(queries, "queries");
    const auto n = static_cast<py::ssize_t>(q.size());
    py::array_t<std::int64_t> index(n);
    py::array_t<double> d2(n);
    auto* out_i = index.mutable_data();
    auto* out_d = d2.mutable_data();
    {
      py::gil_scoped_release free;
      std::visit(
          [&](const auto& tree, const auto& qv) {
            using Q = std::decay_t<decltype(qv)>;
            for (std::size_t i = 0; i < qv.count; ++i) {
              const auto p = CloudTraits<Q>::point(qv, i);
              const auto nb =
                  std::isfinite(max_distance) ? tree.nearest(p, max_distance) : tree.nearest(p);
              out_i[i] = nb ? static_cast<std::int64_t>(nb->index) : -1;
              out_d[i] = nb ? nb->squared_distance : std::numeric_limits<double>::infinity();
            }
          },
          tree_, q.view);
    }
    return py::make_tuple(index, d2);
  }

  /// Per query row the k nearest points, nearest first: (M, k) indices (-1: fewer points)
  /// and squared distances [m^2] (inf there).
  py::tuple knn(const py::handle& queries, std::size_t k) const {
    if (k == 0)
      throw py::value_error("k: must be >= 1");
    const Points q = points_of(queries, "queries");
    const auto n = static_cast<py::ssize_t>(q.size());
    py::array_t<std::int64_t> index({n, static_cast<py::ssize_t>(k)});
    py::array_t<double> d2({n, static_cast<py::ssize_t>(k)});
    auto* out_i = index.mutable_data();
    auto* out_d = d2.mutable_data();
    {
      py::gil_scoped_release free;
      std::vector<Neighbor> found(k);
      std::visit(
          [&](const auto& tree, const auto& qv) {
            using Q = std::decay_t<decltype(qv)>;
            for (std::size_t i = 0; i < qv.count; ++i) {
              const std::size_t got = tree.knn(CloudTraits<Q>::point(qv, i), found);
              for (std::size_t j = 0; j < k; ++j) {
                out_i[i * k + j] = j < got ? static_cast<std::int64_t>(found[j].index) : -1;
                out_d[i * k + j] =
                    j < got ? found[j].squared_distance : std::numeric_limits<double>::infinity();
              }
            }
          },
          tree_, q.view);
    }
    return py::make_tuple(index, d2);
  }

  /// Every point within `radius` [m] of one query point (3,), nearest first: indices and
  /// squared distances [m^2].
  py::tuple radius(const py::handle& query, double radius) const {
    const auto q = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(query);
    if (!q || q.ndim() != 1 || q.shape(0) != 3)
      throw py::value_error("query: expected shape (3,)");
    const Eigen::Vector3d p(q.at(0), q.at(1), q.at(2));
    std::vector<Neighbor> found;
    {
      py::gil_scoped_release free;
      std::visit([&](const auto& tree) { tree.radius(p, radius, found); }, tree_);
    }
    py::array_t<std::int64_t> index(static_cast<py::ssize_t>(found.size()));
    py::array_t<double> d2(static_cast<py::ssize_t>(found.size()));
    for (std::size_t j = 0; j < found.size(); ++j) {
      index.mutable_at(static_cast<py::ssize_t>(j)) = found[j].index;
      d2.mutable_at(static_cast<py::ssize_t>(j)) = found[j].squared_distance;
    }
    return py::make_tuple(index, d2);
  }

  [[nodiscard]] std::size_t indexed_count() const {
    return std::visit([](const auto& t) { return t.indexed_count(); }, tree_);
  }
  [[nodiscard]] const Tree& tree() const noexcept { return tree_; }

 private:
  static Tree make_tree(const View& v, const KdTreeParams& params) {
    return std::visit(
        [&](const auto& cloud) -> Tree {
          return Tree(std::in_place_type<KdTree<std::decay_t<decltype(cloud)>>>, cloud, params);
        },
        v);
  }

  Points points_;
  Tree tree_;
};

}  // namespace handpose::python
