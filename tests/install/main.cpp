// SPDX-License-Identifier: BSD-3-Clause
// Registers a cloud onto a moved copy of itself through the installed package.
#include <cstdio>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <handpose/handpose.hpp>

int main() {
  std::vector<Eigen::Vector3f> model;
  for (int i = 0; i < 20; ++i) {
    for (int j = 0; j < 20; ++j) {
      const float x = 0.005f * static_cast<float>(i);
      const float y = 0.005f * static_cast<float>(j);
      model.emplace_back(x, y, 0.02f * x * y * 100.0f + 0.01f * x);
    }
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() << 0.001, -0.0008, 0.0005;  // under half the 5 mm grid spacing
  std::vector<Eigen::Vector3f> data;
  for (const auto& p : model)
    data.push_back((T * p.cast<double>()).cast<float>());
  const handpose::KdTree tree(data);
  const auto r = handpose::icp(model, tree);
  const double err = (r.T_target_source.translation() - T.translation()).norm();
  std::printf("handpose %d: rmse %.6f m, translation error %.2e m\n", HANDPOSE_VERSION, r.rmse,
              err);
  return r.ok() && err < 1e-4 ? 0 : 1;
}
