// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// A small reader for ASCII PCD files (the PCL test clouds), for tests only: the library has
// no I/O. Reads the x, y, z fields whatever else the file holds.

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace handpose::test {

struct AsciiPcd {
  std::vector<Eigen::Vector3f> points;
  std::size_t width = 0;
  std::size_t height = 0;
};

inline AsciiPcd read_ascii_pcd(const std::string& path) {
  std::ifstream in(path);
  if (!in)
    throw std::runtime_error(path + ": cannot open");
  AsciiPcd pcd;
  std::vector<std::string> fields;
  std::size_t points = 0;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#')
      continue;
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "FIELDS") {
      std::string f;
      while (ls >> f)
        fields.push_back(f);
    } else if (key == "WIDTH") {
      ls >> pcd.width;
    } else if (key == "HEIGHT") {
      ls >> pcd.height;
    } else if (key == "POINTS") {
      ls >> points;
    } else if (key == "DATA") {
      std::string kind;
      ls >> kind;
      if (kind != "ascii")
        throw std::runtime_error(path + ": only DATA ascii is supported here");
      break;
    }
  }
  int ix = -1, iy = -1, iz = -1;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (fields[i] == "x")
      ix = static_cast<int>(i);
    if (fields[i] == "y")
      iy = static_cast<int>(i);
    if (fields[i] == "z")
      iz = static_cast<int>(i);
  }
  if (ix < 0 || iy < 0 || iz < 0)
    throw std::runtime_error(path + ": no x y z fields");
  std::vector<double> values(fields.size());
  while (pcd.points.size() < points && std::getline(in, line)) {
    std::istringstream ls(line);
    for (auto& v : values) {
      std::string tok;
      if (!(ls >> tok))
        throw std::runtime_error(path + ": short data line");
      v = std::stod(tok);  // accepts nan
    }
    pcd.points.emplace_back(static_cast<float>(values[static_cast<std::size_t>(ix)]),
                            static_cast<float>(values[static_cast<std::size_t>(iy)]),
                            static_cast<float>(values[static_cast<std::size_t>(iz)]));
  }
  if (pcd.points.size() != points)
    throw std::runtime_error(path + ": truncated data");
  return pcd;
}

}  // namespace handpose::test
