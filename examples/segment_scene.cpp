// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
//
// segment_scene: the paper's first two stages on a cloud file. Removes the dominant planes
// (RANSAC), clusters what is left (DBSCAN) and writes the clusters as one PLY in colours.
//
//   segment_scene CLOUD.ply|CLOUD.pcd [--threshold M] [--eps M] [--min-points N] [--out FILE]
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include <handpose/segmentation.hpp>

#include "common/args.hpp"
#include "io/pcd.hpp"
#include "io/ply.hpp"
#include "io/snapshot.hpp"

namespace {

constexpr const char* usage =
    "usage: segment_scene CLOUD.ply|CLOUD.pcd [--threshold M] [--eps M] [--min-points N] "
    "[--out FILE]\n"
    "  --threshold M   RANSAC inlier distance [m], 0.0001-1 (default 0.015)\n"
    "  --eps M         DBSCAN radius [m], 0.0001-1 (default 0.02)\n"
    "  --min-points N  DBSCAN core points, 1-1000000 (default 10)\n"
    "  --out FILE      the clusters as a coloured PLY (default clusters.ply)\n"
    "exit codes: 0 done, 1 the cloud could not be read or the PLY written, 2 a wrong command "
    "line\n";

struct Options {
  std::string in, out = "clusters.ply";
  handpose::RemovePlanesParams planes{.ransac = {.distance_threshold = 0.015, .seed = 1}};
  handpose::DbscanParams dbscan{.eps = 0.02, .min_points = 10};
};

/// The command line; throws std::invalid_argument naming the option that is wrong, before any
/// file is read.
Options parse(int argc, char** argv) {
  namespace ex = handpose::examples;
  if (argc < 2 || std::string(argv[1]).rfind("--", 0) == 0)
    throw std::invalid_argument("needs a cloud file first");
  Options o;
  o.in = argv[1];
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc)
      throw std::invalid_argument("missing value after " + a);
    const std::string v = argv[++i];
    if (a == "--threshold")
      o.planes.ransac.distance_threshold = ex::parse_number(a, v, 1e-4, 1.0);
    else if (a == "--eps")
      o.dbscan.eps = ex::parse_number(a, v, 1e-4, 1.0);
    else if (a == "--min-points")
      o.dbscan.min_points = ex::parse_integer<std::size_t>(a, v, 1, 1'000'000);
    else if (a == "--out")
      o.out = v;
    else
      throw std::invalid_argument("unknown option " + a);
  }
  o.planes.validate();
  o.dbscan.validate();
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  try {
    o = parse(argc, argv);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "segment_scene: %s\n%s", e.what(), usage);
    return 2;
  }
  const std::string& in = o.in;
  try {
    const std::vector<Eigen::Vector3f> cloud =
        in.ends_with(".pcd") ? handpose::io::read_pcd(in).points : handpose::io::read_ply(in);
    const auto bg = handpose::remove_planes(cloud, o.planes);
    std::printf("%s: %zu points, %zu planes removed, %zu left\n", in.c_str(), cloud.size(),
                bg.planes.size(), bg.remaining.size());
    for (const auto& p : bg.planes) {
      std::printf("  plane n = (%.3f, %.3f, %.3f), d = %.3f: %zu inliers\n", p.plane[0], p.plane[1],
                  p.plane[2], p.plane[3], p.inliers.size());
    }
    const auto c = handpose::cluster_dbscan(cloud, bg.remaining, o.dbscan);
    std::printf("  %d clusters:", c.cluster_count);
    for (const auto s : c.sizes)
      std::printf(" %u", s);
    std::printf("\n");
    std::vector<Eigen::Vector3f> pts;
    std::vector<std::array<std::uint8_t, 3>> colours;
    for (std::size_t k = 0; k < c.labels.size(); ++k) {
      if (c.labels[k] < 0)
        continue;
      pts.push_back(cloud[bg.remaining[k]]);
      colours.push_back(handpose::io::cluster_tint(c.labels[k]));
    }
    handpose::io::write_ply_colored(o.out, pts, colours);
    std::printf("  wrote %s (%zu points, a colour per cluster)\n", o.out.c_str(), pts.size());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "segment_scene: %s\n", e.what());
    return 1;
  }
  return 0;
}
