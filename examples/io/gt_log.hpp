// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// 3DMatch-style gt.log: blocks of "i j n" followed by a 4 x 4 matrix mapping cloud j into
// cloud i.

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace handpose::io {

namespace detail {

/// The numbers on the next line that has any; false at the end of the file.
/// @throws std::runtime_error naming the file, the line and the token that is no number
inline bool gt_log_numbers(std::istream& in, const std::string& path, int& line_no,
                           std::vector<double>& out) {
  out.clear();
  for (std::string line; out.empty() && std::getline(in, line);) {
    ++line_no;
    std::istringstream words(line);
    for (std::string w; words >> w;) {
      double v = 0.0;
      const auto [end, ec] = std::from_chars(w.data(), w.data() + w.size(), v);
      if (ec != std::errc() || end != w.data() + w.size() || !std::isfinite(v))
        throw std::runtime_error(path + ": line " + std::to_string(line_no) +
                                 ": expected a finite number, not '" + w + "'");
      out.push_back(v);
    }
  }
  return !out.empty();
}

}  // namespace detail

/// The matrix of pair (i, j) in a gt.log read from `in`; `path` names it in errors.
/// @throws std::runtime_error naming the file and the line when it is not a gt.log, or holds
///         no such pair
inline Eigen::Isometry3d parse_gt_log_pair(std::istream& in, const std::string& path, int i,
                                           int j) {
  int line_no = 0;
  std::vector<double> v;
  const auto fail = [&](const std::string& what) {
    throw std::runtime_error(path + ": line " + std::to_string(line_no) + ": " + what);
  };
  while (detail::gt_log_numbers(in, path, line_no, v)) {
    if (v.size() != 3 || v[0] != std::floor(v[0]) || v[1] != std::floor(v[1]))
      fail("expected a pair's header 'i j n'");
    const double a = v[0], b = v[1];
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r) {
      if (!detail::gt_log_numbers(in, path, line_no, v))
        fail("the file ends inside a matrix");
      if (v.size() != 4)
        fail("expected a matrix row of 4 numbers");
      m.row(r) = Eigen::Vector4d(v[0], v[1], v[2], v[3]).transpose();
    }
    if (a == i && b == j) {
      Eigen::Isometry3d T;
      T.matrix() = m;
      return T;
    }
  }
  throw std::runtime_error(path + ": no pair " + std::to_string(i) + " " + std::to_string(j));
}

/// The matrix of pair (i, j) in the gt.log file `path` (see parse_gt_log_pair).
/// @throws std::runtime_error naming the file when it cannot be opened, or as parse_gt_log_pair
inline Eigen::Isometry3d read_gt_log_pair(const std::string& path, int i, int j) {
  std::ifstream in(path);
  if (!in)
    throw std::runtime_error(path + ": cannot open");
  return parse_gt_log_pair(in, path, i, j);
}

}  // namespace handpose::io
