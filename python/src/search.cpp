// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// handpose.KdTree.
#include <limits>

#include "bindings.hpp"
#include "kdtree.hpp"

namespace handpose::python {

void bind_search(py::module_& m) {
  py::class_<PyKdTree>(m, "KdTree",
                       "KdTree(points, max_leaf_size=10): exact nearest-neighbour search over "
                       "the finite points of an (N, 3) array. The tree reads the array in place "
                       "and keeps it alive: do not change it while the tree is used.")
      .def(py::init<const py::handle&, std::size_t>(), py::arg("points"),
           py::arg("max_leaf_size") = 10)
      .def("nearest", &PyKdTree::nearest, py::arg("queries"),
           py::arg("max_distance") = std::numeric_limits<double>::infinity(),
           "nearest(queries, max_distance=inf) -> (indices int64 (M,), squared distances "
           "[m^2] (M,)): per query row the nearest indexed point within max_distance [m], "
           "-1 and inf where there is none.")
      .def("knn", &PyKdTree::knn, py::arg("queries"), py::arg("k"),
           "knn(queries, k) -> (indices int64 (M, k), squared distances [m^2] (M, k)): per "
           "query row the k nearest points, nearest first; -1 and inf past the points there "
           "are.")
      .def("radius", &PyKdTree::radius, py::arg("query"), py::arg("radius"),
           "radius(query, radius) -> (indices int64, squared distances [m^2]): every point "
           "within radius [m] of the query point (3,), nearest first.")
      .def_property_readonly("indexed_count", &PyKdTree::indexed_count,
                             "The number of finite points indexed.");
}

}  // namespace handpose::python
