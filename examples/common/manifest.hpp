// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// A manifest of labelled depth frames (../shared/data/real/asl_kinect_dev/manifest.tsv): one
// frame a line, tab-separated: path (relative to the manifest), format, depth scale [m per
// unit], fx,fy,cx,cy, max depth [m], label, notes. Lines starting with '#' are comments.
#pragma once

#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "../io/depth.hpp"
#include "../io/png.hpp"

namespace handpose::examples {

/// One labelled frame of a manifest.
struct ManifestEntry {
  std::string path;   ///< the frame's file, resolved against the manifest's folder
  std::string name;   ///< the path as the manifest writes it
  std::string label;  ///< the true gesture ("palm", "fist", ..., "other")
  std::string notes;
  io::DepthParams depth;  ///< how to turn the stored values into metres
};

/// The whole of `v` as a finite number, or nothing (std::stod accepts a prefix, "nan", "inf").
[[nodiscard]] inline std::optional<double> finite_number(const std::string& v) {
  std::size_t used = 0;
  double d = 0.0;
  try {
    d = std::stod(v, &used);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  if (used != v.size() || !std::isfinite(d))
    return std::nullopt;
  return d;
}

namespace detail {

/// The number in field `what` of manifest line `where`: finite, and > 0 where `positive`.
inline double manifest_number(const std::string& v, const std::string& where,
                              const std::string& what, bool positive = true) {
  const std::optional<double> d = finite_number(v);
  if (!d || (positive && !(*d > 0.0))) {
    throw std::runtime_error(where + ": " + what + " must be a " +
                             (positive ? "number > 0" : "finite number") + ", not '" + v + "'");
  }
  return *d;
}

}  // namespace detail

/// The frames of the manifest at `file`.
/// @throws std::runtime_error naming the file and line for a file that cannot be read, a
///         line with fewer than six fields, an unknown format or a bad number
inline std::vector<ManifestEntry> read_manifest(const std::string& file) {
  std::ifstream in(file);
  if (!in)
    throw std::runtime_error(file + ": cannot read");
  const std::filesystem::path dir = std::filesystem::path(file).parent_path();
  std::vector<ManifestEntry> out;
  int number = 0;
  for (std::string line; std::getline(in, line);) {
    ++number;
    if (line.empty() || line[0] == '#')
      continue;
    const std::string where = file + ":" + std::to_string(number);
    std::vector<std::string> f;
    std::istringstream ss(line);
    for (std::string field; std::getline(ss, field, '\t');)
      f.push_back(field);
    if (f.size() < 6)
      throw std::runtime_error(where +
                               ": needs path, format, depth scale, fx,fy,cx,cy, max "
                               "depth and label, tab-separated");
    if (f[1] != "png16")
      throw std::runtime_error(where + ": format '" + f[1] + "' is not png16");
    ManifestEntry e;
    e.name = f[0];
    e.path = (dir / f[0]).string();
    e.depth.scale = detail::manifest_number(f[2], where, "the depth scale");
    std::vector<std::string> k;
    std::istringstream ks(f[3]);
    for (std::string v; std::getline(ks, v, ',');)
      k.push_back(v);
    if (k.size() != 4)
      throw std::runtime_error(where + ": intrinsics must be fx,fy,cx,cy, not '" + f[3] + "'");
    e.depth.intrinsics = {detail::manifest_number(k[0], where, "fx"),
                          detail::manifest_number(k[1], where, "fy"),
                          detail::manifest_number(k[2], where, "cx", false),
                          detail::manifest_number(k[3], where, "cy", false)};
    e.depth.max_depth = detail::manifest_number(f[4], where, "the max depth");
    e.label = f[5];
    e.notes = f.size() > 6 ? f[6] : "";
    out.push_back(std::move(e));
  }
  return out;
}

}  // namespace handpose::examples
