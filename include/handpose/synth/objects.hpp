// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <handpose/synth/hand.hpp>
#include <handpose/synth/primitives.hpp>

namespace handpose::synth {

/// Dimensions of the objects [m].
struct ObjectDimensions {
  double ball_radius = 0.045;  ///< a tennis-ball-to-softball size ball
  /// A 0.5 l bottle: a body of this radius and height, a shoulder, a neck and a cap; about
  /// 210 mm tall in all.
  double bottle_radius = 0.033;
  double bottle_body = 0.140;
  double bottle_shoulder = 0.035;
  double bottle_neck_radius = 0.013;
  double bottle_neck = 0.020;
  double bottle_cap_radius = 0.015;
  double bottle_cap = 0.015;

  [[nodiscard]] double bottle_height() const {
    return bottle_body + bottle_shoulder + bottle_neck + bottle_cap;
  }
  void validate() const {
    for (const double v : {ball_radius, bottle_radius, bottle_body, bottle_shoulder,
                           bottle_neck_radius, bottle_neck, bottle_cap_radius, bottle_cap}) {
      if (!(v > 0.0) || !std::isfinite(v))
        throw std::invalid_argument("ObjectDimensions: every dimension must be > 0 and finite");
    }
    if (bottle_neck_radius >= bottle_radius || bottle_cap_radius >= bottle_radius)
      throw std::invalid_argument(
          "ObjectDimensions: the neck and cap must be narrower than the body");
  }
};

/// The ball in its own frame: centred at the origin (its rotation is not observable).
[[nodiscard]] inline Scene make_ball(const ObjectDimensions& d = {}) {
  d.validate();
  Scene s;
  s.add(Primitive::sphere(Eigen::Vector3d::Zero(), d.ball_radius, Label::object));
  return s;
}

/// The bottle in its own frame: the axis is +y (bottom to cap), the origin on the axis at half
/// the total height (its rotation about the axis is not observable).
[[nodiscard]] inline Scene make_bottle(const ObjectDimensions& d = {}) {
  d.validate();
  Scene s;
  const double h = d.bottle_height();
  double y = -h / 2;
  const auto at = [&](double dy) { return Eigen::Vector3d(0.0, y + dy, 0.0); };
  s.add(Primitive::cylinder(at(0.0), at(d.bottle_body), d.bottle_radius, Label::object));
  y += d.bottle_body;
  // The shoulder: the upper half of an ellipsoid as wide as the body.
  s.add(Primitive::ellipsoid(at(0.0), Eigen::Matrix3d::Identity(),
                             {d.bottle_radius, d.bottle_shoulder, d.bottle_radius}, Label::object));
  y += d.bottle_shoulder * 0.9;
  s.add(Primitive::cylinder(at(0.0), at(d.bottle_neck + d.bottle_shoulder * 0.1),
                            d.bottle_neck_radius, Label::object));
  y += d.bottle_neck + d.bottle_shoulder * 0.1;
  s.add(Primitive::cylinder(at(0.0), at(d.bottle_cap), d.bottle_cap_radius, Label::object));
  return s;
}

/// Where a grasped object sits in the hand frame (T_hand_object), fitted to the posed hand:
/// the ball's centre at the ball radius from the fingertips and the thumb tip, least squares;
/// the bottle's axis along the hand's x (the knuckle line) at the bottle radius from the middle
/// phalanges and the thumb.
[[nodiscard]] inline Eigen::Isometry3d grasp_placement(const HandJoints& j, bool ball,
                                                       const ObjectDimensions& d = {},
                                                       const HandDimensions& hd = {}) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  // Contact points and the distance from each to the object's centre (or axis).
  std::vector<Eigen::Vector3d> pts;
  std::vector<double> dist;
  for (std::size_t f = 0; f < 4; ++f) {
    pts.push_back(ball ? j.fingers[f][3] : j.fingers[f][2]);
    dist.push_back((ball ? d.ball_radius : d.bottle_radius) + hd.finger_radius[f] * hd.scale * 0.8);
  }
  pts.push_back(j.thumb[3]);
  dist.push_back((ball ? d.ball_radius : d.bottle_radius) + hd.thumb_radius * hd.scale * 0.9);
  // Gauss-Newton from a point in front of the palm.
  Eigen::Vector3d c(0.0, 0.03, 0.07);
  for (int it = 0; it < 50; ++it) {
    Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
    Eigen::Vector3d Jtr = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < pts.size(); ++k) {
      Eigen::Vector3d v = c - pts[k];
      if (!ball)
        v.x() = 0.0;  // distance to the axis: ignore x
      const double n = std::max(v.norm(), 1e-9);
      const Eigen::Vector3d g = v / n;
      JtJ += g * g.transpose();
      Jtr += g * (n - dist[k]);
    }
    if (!ball)
      JtJ(0, 0) += 1.0;  // x is free: keep it where it is
    const Eigen::Vector3d step = JtJ.ldlt().solve(Jtr);
    c -= step;
    if (step.norm() < 1e-9)
      break;
  }
  if (!ball) {
    // Centre the bottle's grip on the fingers along the axis; the axis is the hand's x.
    c.x() = (j.fingers[0][2].x() + j.fingers[3][2].x()) / 2;
    // The bottle frame: its axis (+y, towards the cap) along the hand's +x (the cap on the
    // thumb side), its z out of the palm.
    Eigen::Matrix3d R;
    R.col(1) = Eigen::Vector3d::UnitX();
    R.col(2) = Eigen::Vector3d::UnitZ();
    R.col(0) = R.col(1).cross(R.col(2));
    T.linear() = R;
  }
  T.translation() = c;
  return T;
}

}  // namespace handpose::synth
