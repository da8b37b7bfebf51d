// SPDX-License-Identifier: BSD-3-Clause
// Must NOT compile: a dynamic-size Eigen matrix is neither 3xN nor Nx3, and the error must
// name the point_cloud concept (checked by the test concept_error_names_point_cloud).
#include <Eigen/Core>
#include <handpose/search.hpp>

int main() {
  const Eigen::MatrixXf m(3, 10);
  const handpose::KdTree tree(m);
  return static_cast<int>(tree.indexed_count());
}
