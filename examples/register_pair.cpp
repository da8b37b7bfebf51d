// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
//
// register_pair: ICP of one cloud file onto another. With a 3DMatch-style gt.log (blocks of
// "i j n" and a 4x4 matrix mapping cloud j into cloud i) it starts from the ground truth
// turned by --perturb degrees and centimetres, and reports the error left.
//
//   register_pair SOURCE TARGET [--truth GT.LOG I J] [--perturb DEG,CM] [--voxel M]
//                 [--max-distance M] [--iterations N]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

#include <handpose/cloud.hpp>
#include <handpose/registration.hpp>

#include "io/gt_log.hpp"
#include "io/pcd.hpp"
#include "io/ply.hpp"

namespace {

std::vector<Eigen::Vector3f> load(const std::string& path) {
  return path.ends_with(".pcd") ? handpose::io::read_pcd(path).points
                                : handpose::io::read_ply(path);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr,
                 "usage: register_pair SOURCE TARGET [--truth GT.LOG I J] [--perturb DEG,CM] "
                 "[--voxel M] [--max-distance M] [--iterations N]\n");
    return 2;
  }
  const std::string source_path = argv[1], target_path = argv[2];
  std::string truth_path;
  int ti = 0, tj = 0;
  double perturb_deg = 5.0, perturb_cm = 5.0, voxel = 0.01, max_distance = 0.05;
  int iterations = 50;
  for (int k = 3; k < argc; ++k) {
    const std::string a = argv[k];
    const auto next = [&]() -> std::string {
      if (k + 1 >= argc) {
        std::fprintf(stderr, "register_pair: missing value after %s\n", a.c_str());
        std::exit(2);
      }
      return argv[++k];
    };
    if (a == "--truth") {
      truth_path = next();
      ti = std::atoi(next().c_str());
      tj = std::atoi(next().c_str());
    } else if (a == "--perturb") {
      std::stringstream ss(next());
      char comma = 0;
      ss >> perturb_deg >> comma >> perturb_cm;
    } else if (a == "--voxel") {
      voxel = std::atof(next().c_str());
    } else if (a == "--max-distance") {
      max_distance = std::atof(next().c_str());
    } else if (a == "--iterations") {
      iterations = std::atoi(next().c_str());
    } else {
      std::fprintf(stderr, "register_pair: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  try {
    const auto source_full = load(source_path);
    const auto target = load(target_path);
    const auto source = voxel > 0.0 ? handpose::voxel_downsample(source_full, voxel) : source_full;
    Eigen::Isometry3d initial = Eigen::Isometry3d::Identity();
    std::optional<Eigen::Isometry3d> truth;
    if (!truth_path.empty()) {
      truth = handpose::io::read_gt_log_pair(truth_path, ti, tj);
      // The truth turned about a fixed axis by perturb_deg and moved perturb_cm.
      const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, 3).normalized();
      Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
      delta.linear() =
          Eigen::AngleAxisd(perturb_deg * std::numbers::pi / 180, axis).toRotationMatrix();
      delta.translation() = Eigen::Vector3d(3, -2, 1).normalized() * perturb_cm / 100.0;
      initial = delta * *truth;
    }
    const auto t0 = std::chrono::steady_clock::now();
    const handpose::KdTree tree(target);
    const auto r = handpose::icp(
        source, tree, {.max_iterations = iterations, .max_correspondence_distance = max_distance},
        initial);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::printf("%s (%zu points, %zu after a %.3f m voxel grid) -> %s (%zu points)\n",
                source_path.c_str(), source_full.size(), source.size(), voxel, target_path.c_str(),
                target.size());
    std::printf("icp: %s, %d iterations%s, rmse %.2f mm, fitness %.3f, %.1f ms\n",
                r.ok() ? "ok" : "failed", r.iterations, r.converged ? " (converged)" : "",
                r.rmse * 1e3, r.fitness, ms);
    const Eigen::Matrix4d M = r.T_target_source.matrix();
    for (int row = 0; row < 4; ++row)
      std::printf("  %10.6f %10.6f %10.6f %10.6f\n", M(row, 0), M(row, 1), M(row, 2), M(row, 3));
    if (truth) {
      const auto err = [&](const Eigen::Isometry3d& T) {
        const Eigen::Isometry3d d = truth->inverse() * T;
        return std::pair{Eigen::AngleAxisd(d.linear()).angle() * 180 / std::numbers::pi,
                         d.translation().norm() * 1e3};
      };
      const auto [r0, t0mm] = err(initial);
      const auto [r1, t1mm] = err(r.T_target_source);
      std::printf("against %s (%d %d): start %.2f deg / %.1f mm, after ICP %.2f deg / %.1f mm\n",
                  truth_path.c_str(), ti, tj, r0, t0mm, r1, t1mm);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "register_pair: %s\n", e.what());
    return 1;
  }
  return 0;
}
