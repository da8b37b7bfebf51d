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
#include <fstream>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include <handpose/cloud.hpp>
#include <handpose/registration.hpp>

#include "common/args.hpp"
#include "io/gt_log.hpp"
#include "io/pcd.hpp"
#include "io/ply.hpp"

namespace {

constexpr const char* usage =
    "usage: register_pair SOURCE TARGET [--truth GT.LOG I J] [--perturb DEG,CM] [--voxel M]\n"
    "                     [--max-distance M] [--iterations N]\n"
    "  --truth GT.LOG I J  start from pair (I, J) of a 3DMatch gt.log, turned by --perturb\n"
    "  --perturb DEG,CM    0-180 degrees, 0-100 cm (default 5,5)\n"
    "  --voxel M           the source's voxel grid [m], 0 (none) or 0.0001-1 (default 0.01)\n"
    "  --max-distance M    ICP's correspondence distance [m], 0.0001-10 (default 0.05)\n"
    "  --iterations N      1-10000 (default 50)\n"
    "exit codes: 0 ICP ok, 1 a file could not be read, 2 a wrong command line, 3 ICP failed "
    "(its Status is printed)\n";

struct Options {
  std::string source, target, truth;
  int ti = 0, tj = 0;
  double perturb_deg = 5.0, perturb_cm = 5.0, voxel = 0.01, max_distance = 0.05;
  int iterations = 50;
};

/// The command line; throws std::invalid_argument naming the option that is wrong.
Options parse(int argc, char** argv) {
  namespace ex = handpose::examples;
  if (argc < 3 || std::string(argv[1]).rfind("--", 0) == 0 ||
      std::string(argv[2]).rfind("--", 0) == 0)
    throw std::invalid_argument("needs a source and a target cloud first");
  Options o;
  o.source = argv[1];
  o.target = argv[2];
  for (int k = 3; k < argc; ++k) {
    const std::string a = argv[k];
    const auto next = [&]() -> std::string {
      if (k + 1 >= argc)
        throw std::invalid_argument("missing value after " + a);
      return argv[++k];
    };
    if (a == "--truth") {
      o.truth = next();
      o.ti = ex::parse_integer(a + " I", next(), 0, std::numeric_limits<int>::max());
      o.tj = ex::parse_integer(a + " J", next(), 0, std::numeric_limits<int>::max());
    } else if (a == "--perturb") {
      const std::string v = next();
      const std::size_t comma = v.find(',');
      if (comma == std::string::npos)
        throw std::invalid_argument("--perturb needs DEG,CM, not '" + v + "'");
      o.perturb_deg = ex::parse_number(a + " DEG", v.substr(0, comma), 0.0, 180.0);
      o.perturb_cm = ex::parse_number(a + " CM", v.substr(comma + 1), 0.0, 100.0);
    } else if (a == "--voxel") {
      o.voxel = ex::parse_number(a, next(), 0.0, 1.0);
      if (o.voxel > 0.0 && o.voxel < 1e-4)
        throw std::invalid_argument("--voxel must be 0 or lie within 0.0001 and 1");
    } else if (a == "--max-distance") {
      o.max_distance = ex::parse_number(a, next(), 1e-4, 10.0);
    } else if (a == "--iterations") {
      o.iterations = ex::parse_integer(a, next(), 1, 10'000);
    } else {
      throw std::invalid_argument("unknown option " + a);
    }
  }
  return o;
}

std::vector<Eigen::Vector3f> load(const std::string& path) {
  return path.ends_with(".pcd") ? handpose::io::read_pcd(path).points
                                : handpose::io::read_ply(path);
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  try {
    o = parse(argc, argv);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "register_pair: %s\n%s", e.what(), usage);
    return 2;
  }
  const std::string &source_path = o.source, &target_path = o.target, &truth_path = o.truth;
  const int ti = o.ti, tj = o.tj;
  const double perturb_deg = o.perturb_deg, perturb_cm = o.perturb_cm, voxel = o.voxel;
  bool failed = false;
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
        source, tree,
        {.max_iterations = o.iterations, .max_correspondence_distance = o.max_distance}, initial);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::printf("%s (%zu points, %zu after a %.3f m voxel grid) -> %s (%zu points)\n",
                source_path.c_str(), source_full.size(), source.size(), voxel, target_path.c_str(),
                target.size());
    std::printf("icp: %s, %d iterations%s, rmse %.2f mm, fitness %.3f, %.1f ms\n",
                std::string(handpose::to_string(r.status)).c_str(), r.iterations,
                r.converged ? " (converged)" : "", r.rmse * 1e3, r.fitness, ms);
    failed = !r.ok();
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
  if (failed) {
    std::fprintf(stderr, "register_pair: icp failed (status above)\n");
    return 3;
  }
  return 0;
}
