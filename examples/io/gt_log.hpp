// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// 3DMatch-style gt.log: blocks of "i j n" followed by a 4 x 4 matrix mapping cloud j into
// cloud i.

#include <fstream>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

namespace handpose::io {

/// The matrix of pair (i, j) in a gt.log.
/// @throws std::runtime_error when the file cannot be opened or holds no such pair
inline Eigen::Isometry3d read_gt_log_pair(const std::string& path, int i, int j) {
  std::ifstream in(path);
  if (!in)
    throw std::runtime_error(path + ": cannot open");
  int a = 0, b = 0, n = 0;
  while (in >> a >> b >> n) {
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c)
        in >> m(r, c);
    }
    if (!in)
      break;
    if (a == i && b == j) {
      Eigen::Isometry3d T;
      T.matrix() = m;
      return T;
    }
  }
  throw std::runtime_error(path + ": no pair " + std::to_string(i) + " " + std::to_string(j));
}

}  // namespace handpose::io
