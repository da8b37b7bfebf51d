// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
//
// quickstart: register two clouds. A curved hand-sized patch (the model) is moved by a known
// transform (the data); stochastic ICP finds the pose from scratch, and ICP refines it.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <handpose/handpose.hpp>

int main() {
  // 1. Two clouds: any point_cloud type works; here std::vector<Eigen::Vector3f>.
  std::vector<Eigen::Vector3f> model;
  handpose::Rng rng(1);  // seeded: the same cloud on every platform
  for (int i = 0; i < 2000; ++i) {
    const double x = -0.09 + 0.18 * rng.unit();  // one draw per statement
    const double y = -0.05 + 0.10 * rng.unit();
    // A curved, asymmetric patch the size of a hand: a bump on a twisted saddle.
    const double z = 0.03 * std::exp(-((x - 0.03) * (x - 0.03) + y * y) / 0.0015) + 0.4 * x * y +
                     0.3 * x * x - 0.2 * y * y;
    model.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
  }
  Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();
  truth.linear() = Eigen::AngleAxisd(100.0 * std::numbers::pi / 180.0,
                                     Eigen::Vector3d(0.3, 1.0, 0.2).normalized())
                       .toRotationMatrix();
  truth.translation() << 0.05, -0.02, 1.8;  // 1.8 m in front of the camera
  std::vector<Eigen::Vector3f> data;
  for (const auto& p : model)
    data.push_back((truth * p.cast<double>()).cast<float>());

  // 2. Index the data once; register the model onto it.
  const handpose::KdTree tree(data);
  const auto found = handpose::stochastic_icp(model, tree, {.seed = 1, .num_threads = 2});
  const auto refined = handpose::icp(model, tree, {.max_iterations = 50}, found.T_target_source);

  // 3. Judge the result by what it carries.
  const Eigen::Matrix3d dR = truth.linear().transpose() * refined.T_target_source.linear();
  const double angle_deg =
      std::acos(std::clamp((dR.trace() - 1.0) / 2.0, -1.0, 1.0)) * 180.0 / std::numbers::pi;
  const double offset_mm =
      (truth.translation() - refined.T_target_source.translation()).norm() * 1000.0;
  std::printf("stochastic ICP: status %s, best restart %d, rmse %.3f mm\n",
              handpose::to_string(found.status).data(), found.best_restart, found.rmse * 1000);
  std::printf("ICP refinement: %d iterations, converged %s, rmse %.3f mm, fitness %.2f\n",
              refined.iterations, refined.converged ? "yes" : "no", refined.rmse * 1000,
              refined.fitness);
  std::printf("error against the truth: %.4f deg, %.3f mm\n", angle_deg, offset_mm);
  std::printf("T_target_source =\n");
  for (int r = 0; r < 4; ++r) {
    const auto row = refined.T_target_source.matrix().row(r);
    std::printf("  [% .5f % .5f % .5f % .5f]\n", row(0), row(1), row(2), row(3));
  }
  return refined.ok() && angle_deg < 1.0 && offset_mm < 1.0 ? 0 : 1;
}
