// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
//
// segment_scene: the paper's first two stages on a cloud file. Removes the dominant planes
// (RANSAC), clusters what is left (DBSCAN) and writes the clusters as one PLY in colours.
//
//   segment_scene CLOUD.ply|CLOUD.pcd [--threshold M] [--eps M] [--min-points N] [--out FILE]
#include <cstdio>
#include <cstdlib>
#include <string>

#include <handpose/segmentation.hpp>

#include "io/pcd.hpp"
#include "io/ply.hpp"
#include "io/snapshot.hpp"

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]).rfind("--", 0) == 0) {
    std::fprintf(stderr,
                 "usage: segment_scene CLOUD.ply|CLOUD.pcd [--threshold M] [--eps M] "
                 "[--min-points N] [--out FILE]\n");
    return 2;
  }
  const std::string in = argv[1];
  double threshold = 0.015, eps = 0.02;
  int min_points = 10;
  std::string out = "clusters.ply";
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--threshold")
      threshold = std::atof(argv[i + 1]);
    else if (a == "--eps")
      eps = std::atof(argv[i + 1]);
    else if (a == "--min-points")
      min_points = std::atoi(argv[i + 1]);
    else if (a == "--out")
      out = argv[i + 1];
    else {
      std::fprintf(stderr, "segment_scene: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  try {
    const std::vector<Eigen::Vector3f> cloud =
        in.ends_with(".pcd") ? handpose::io::read_pcd(in).points : handpose::io::read_ply(in);
    const auto bg =
        handpose::remove_planes(cloud, {.ransac = {.distance_threshold = threshold, .seed = 1}});
    std::printf("%s: %zu points, %zu planes removed, %zu left\n", in.c_str(), cloud.size(),
                bg.planes.size(), bg.remaining.size());
    for (const auto& p : bg.planes) {
      std::printf("  plane n = (%.3f, %.3f, %.3f), d = %.3f: %zu inliers\n", p.plane[0], p.plane[1],
                  p.plane[2], p.plane[3], p.inliers.size());
    }
    const auto c = handpose::cluster_dbscan(
        cloud, bg.remaining, {.eps = eps, .min_points = static_cast<std::size_t>(min_points)});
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
    handpose::io::write_ply_colored(out, pts, colours);
    std::printf("  wrote %s (%zu points, a colour per cluster)\n", out.c_str(), pts.size());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "segment_scene: %s\n", e.what());
    return 1;
  }
  return 0;
}
