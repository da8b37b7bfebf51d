// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

// The hand's surface as the fit sees it: the model's capsules and palm box placed in the
// camera frame, the signed distance of a point to each, and the Jacobian of a point that
// rides on a bone with respect to the fit's parameters.

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <handpose/model/hand_model.hpp>

namespace handpose {

/// The fit's parameters, in the order of its Jacobians' columns: a rotation increment [rad]
/// (applied on the left, about the camera's axes), a translation increment [m], the global
/// scale, then every DoF of HandPose in Dof order [rad].
inline constexpr int fit_param_count = 7 + dof_count;
using FitVector = Eigen::Matrix<double, fit_param_count, 1>;
using FitJacobianRow = Eigen::Matrix<double, 1, fit_param_count>;

namespace detail {

/// One part of the hand's surface in the camera frame: a capsule (segment a-b, radius) or the
/// palm's box (centre a, the hand's axes, half extents). Ellipsoids are left to the renderer:
/// the fit's palm is the box and its two rounded edges.
struct FitPart {
  bool box = false;
  bool forearm = false;
  int bone = 0;
  Eigen::Vector3d a, b;  ///< [m] camera frame
  double radius = 0.0;   ///< [m] scaled
  Eigen::Vector3d half;  ///< [m] scaled box half extents
  /// A capsule's reference direction across its axis, fixed to its bone (a joint axis of the
  /// bone): what a point on its surface is measured round the axis from.
  Eigen::Vector3d ref = Eigen::Vector3d::UnitX();
  /// A sphere holding the part (centre, radius [m]): what lies farther from it cannot touch it.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double bound = 0.0;
  /// A capsule's frame across its axis (set by PosedHand::place): `ref` made perpendicular
  /// to the axis a -> b, and that turned a quarter round the axis, both unit.
  Eigen::Vector3d across = Eigen::Vector3d::UnitX(), across2 = Eigen::Vector3d::UnitY();
  /// The other parts that may hide a point of this one from the camera (bit i: part i), or
  /// every bit when the parts are too many to tell (PosedHand::place).
  std::uint64_t hiders = ~std::uint64_t{0};
};

/// The DoF whose joint axis is fixed in a bone (its own last joint, or the next joint's
/// first), or -1 for the palm (whose axes are the hand's).
[[nodiscard]] inline int bone_reference_dof(int bone) {
  if (bone == forearm_bone)
    return static_cast<int>(Dof::wrist_flexion);
  if (bone >= finger_bone(0, 0) && bone < thumb_bone(0)) {
    const int f = (bone - finger_bone(0, 0)) / 3, seg = (bone - finger_bone(0, 0)) % 3;
    return static_cast<int>(Dof::index_mcp_flexion) + 4 * f + (seg == 0 ? 0 : seg + 1);
  }
  if (bone == thumb_bone(0))
    return static_cast<int>(Dof::thumb_mcp_abduction);
  if (bone == thumb_bone(1))
    return static_cast<int>(Dof::thumb_mcp_flexion);
  if (bone == thumb_bone(2))
    return static_cast<int>(Dof::thumb_ip);
  return -1;
}

/// Where a point is relative to a part: its signed distance to the surface (< 0 inside), the
/// surface's outward normal there and the point on the part that moves with it (the capsule's
/// axis point, or the box's surface point).
struct PartContact {
  double distance = std::numeric_limits<double>::infinity();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d anchor = Eigen::Vector3d::Zero();
};

/// The posed hand in the camera frame: T_camera_hand, the scale, the parts and the DoFs'
/// axes and pivots moved into the camera frame.
struct PosedHand {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double scale = 1.0;
  std::vector<FitPart> parts;
  std::array<Eigen::Vector3d, dof_count> axis, pivot;
  HandJoints joints;              ///< camera frame
  std::vector<HandPart> surface;  ///< the model's parts in the hand frame, of the last pose

  /// Places `model` in `pose` at (R, t) and `scale` (the parts' vector keeps its capacity).
  void place(const HandModel& model, const HandPose& pose, const Eigen::Matrix3d& R_,
             const Eigen::Vector3d& t_, double s) {
    R = R_;
    t = t_;
    scale = s;
    // A rigid step moves no joint: the hand-frame solution of an unchanged pose is kept.
    if (solved_for_ != &model || solved_pose_.angles != pose.angles) {
      kinematics_ = model.kinematics(pose);
      model.surface_into(pose, true, surface);
      solved_for_ = &model;
      solved_pose_ = pose;
    }
    const HandKinematics& k = kinematics_;
    const auto to_camera = [&](const Eigen::Vector3d& p) -> Eigen::Vector3d {
      return R * (s * p) + t;
    };
    for (std::size_t d = 0; d < axis.size(); ++d) {
      axis[d] = R * k.axis[d];
      pivot[d] = to_camera(k.pivot[d]);
    }
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = s * R;
    T.translation() = t;
    joints = k.joints.transformed(T);
    parts.clear();
    for (const HandPart& h : surface) {
      if (h.shape == HandPart::Shape::ellipsoid)
        continue;
      FitPart f;
      f.box = h.shape == HandPart::Shape::box;
      f.forearm = h.forearm;
      f.bone = h.bone;
      f.a = to_camera(h.a);
      f.b = to_camera(h.b);
      f.radius = s * h.radius;
      f.half = s * h.half;
      f.centre = f.box ? f.a : Eigen::Vector3d((f.a + f.b) / 2);
      f.bound = f.box ? f.half.norm() : (f.b - f.a).norm() / 2 + f.radius;
      const int d = bone_reference_dof(h.bone);
      f.ref = d < 0 ? Eigen::Vector3d(R.col(0)) : axis[static_cast<std::size_t>(d)];
      if (!f.box) {
        const Eigen::Vector3d along = (f.b - f.a).normalized();
        f.across = (f.ref - along * along.dot(f.ref)).normalized();
        f.across2 = along.cross(f.across);
      }
      parts.push_back(f);
    }
    find_hiders();
  }

 private:
  // Each part's hiders: the parts whose bounding sphere meets the cone of sight lines from
  // the camera into its own, and does not lie wholly behind it; no other part can stand
  // between the camera and a point of it (occluded() tests only these).
  void find_hiders() {
    constexpr double margin = 1e-9;  // keeps the test safely looser than occluded()'s
    if (parts.size() > 64)
      return;  // every part is a candidate (hiders' default)
    cone_.resize(parts.size());
    for (std::size_t i = 0; i < parts.size(); ++i) {
      const FitPart& p = parts[i];
      const double d = p.centre.norm();
      // The sphere's half-angle seen from the camera, as its sine and cosine; none (a cosine
      // of -1, seen everywhere) when the camera is inside it.
      const double sine = d > p.bound ? p.bound / d : 1.0;
      cone_[i] = {d > p.bound ? Eigen::Vector3d(p.centre / d) : Eigen::Vector3d::Zero(), d, sine,
                  d > p.bound ? std::sqrt(1.0 - sine * sine) : -1.0};
    }
    for (std::size_t k = 0; k < parts.size(); ++k) {
      std::uint64_t mask = 0;
      const Cone& ck = cone_[k];
      for (std::size_t i = 0; i < parts.size(); ++i) {
        if (i == k)
          continue;
        const Cone& ci = cone_[i];
        // Apart by more than the two half-angles (both below a right angle, so their sum's
        // cosine is monotone): cos(apart) < cos(a_i + a_k).
        const bool beside = ci.cosine > -1.0 && ck.cosine > -1.0 &&
                            ci.dir.dot(ck.dir) < ci.cosine * ck.cosine - ci.sine * ck.sine - margin;
        const bool behind = ci.distance - parts[i].bound > ck.distance + parts[k].bound + margin;
        if (!beside && !behind)
          mask |= std::uint64_t{1} << i;
      }
      parts[k].hiders = mask;
    }
  }
  struct Cone {
    Eigen::Vector3d dir;  // towards the part's sphere centre, unit
    double distance, sine, cosine;
  };
  std::vector<Cone> cone_;  // per part: its bounding sphere as the camera sees it
  // The pose `surface` and kinematics_ were solved for, and of which model (none yet).
  const HandModel* solved_for_ = nullptr;
  HandPose solved_pose_;
  HandKinematics kinematics_;
};

/// A point on a part given in the part's own coordinates, so that it moves with the part: for
/// the box its offset from the centre in the hand's axes, unscaled; for a capsule (u along
/// a-b, cos and sin of the angle round the axis from `ref`) on the surface.
[[nodiscard]] inline Eigen::Vector3d part_point(const FitPart& c, const PosedHand& h,
                                                const Eigen::Vector3d& local) {
  if (c.box)
    return c.a + h.R * (h.scale * local);
  const Eigen::Vector3d ab = c.b - c.a;
  return c.a + local.x() * ab + c.radius * (local.y() * c.across + local.z() * c.across2);
}

/// [rad] The angle round capsule `c`'s axis, from its `across`, of the direction from the
/// axis point at u (0-1 along a-b) towards `towards` (a point off the axis).
[[nodiscard]] inline double capsule_angle(const FitPart& c, double u,
                                          const Eigen::Vector3d& towards) {
  const Eigen::Vector3d w = towards - (c.a + u * (c.b - c.a));
  return std::atan2(w.dot(c.across2), w.dot(c.across));
}

/// The part coordinates (part_point) of the point of capsule `c` at u along its axis and at
/// angle `phi` [rad] round it (capsule_angle()).
[[nodiscard]] inline Eigen::Vector3d capsule_local(double u, double phi) {
  return {u, std::cos(phi), std::sin(phi)};
}

/// The signed distance of `p` to a capsule.
[[nodiscard]] inline PartContact capsule_contact(const FitPart& c, const Eigen::Vector3d& p) {
  const Eigen::Vector3d ab = c.b - c.a;
  const double len2 = ab.squaredNorm();
  const double u = len2 > 0.0 ? std::clamp((p - c.a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  PartContact out;
  out.anchor = c.a + u * ab;
  const Eigen::Vector3d d = p - out.anchor;
  const double n = d.norm();
  out.normal = n > 1e-12 ? Eigen::Vector3d(d / n) : Eigen::Vector3d::UnitZ();
  out.distance = n - c.radius;
  return out;
}

/// The signed distance of `p` to the palm's box (in the hand's axes, centred at a).
[[nodiscard]] inline PartContact box_contact(const FitPart& c, const PosedHand& h,
                                             const Eigen::Vector3d& p) {
  const Eigen::Vector3d q = h.R.transpose() * (p - c.a);
  const Eigen::Vector3d clamped = q.cwiseMax(-c.half).cwiseMin(c.half);
  PartContact out;
  Eigen::Vector3d on, normal;
  if (clamped != q) {  // outside: the nearest point of the box
    on = clamped;
    const Eigen::Vector3d d = q - on;
    const double n = d.norm();
    normal = d / n;
    out.distance = n;
  } else {  // inside: the nearest face
    const Eigen::Vector3d gap = c.half - q.cwiseAbs();
    int axis = 0;
    gap.minCoeff(&axis);
    on = q;
    const double side = q[axis] >= 0.0 ? 1.0 : -1.0;
    on[axis] = side * c.half[axis];
    normal = Eigen::Vector3d::Zero();
    normal[axis] = side;
    out.distance = -gap[axis];
  }
  out.anchor = c.a + h.R * on;
  out.normal = h.R * normal;
  return out;
}

[[nodiscard]] inline PartContact contact(const FitPart& c, const PosedHand& h,
                                         const Eigen::Vector3d& p) {
  return c.box ? box_contact(c, h, p) : capsule_contact(c, p);
}

/// d(signed distance of a fixed point p to the part) / d(parameters), given the contact: the
/// anchor moves with the part's bone, and a capsule's radius grows with the scale (unless the
/// anchor is on the surface already: `radius_grows` false, for the distance of p to a point of
/// the part, n = (p - anchor) / |p - anchor|). `joints` false leaves the DoFs' columns zero
/// (a rigid step reads only the global ones).
inline void distance_jacobian(const PosedHand& h, const FitPart& part, const PartContact& c,
                              FitJacobianRow& J, bool radius_grows = true, bool joints = true) {
  J.setZero();
  const Eigen::Vector3d& n = c.normal;
  const Eigen::Vector3d lever = c.anchor - h.t;
  // The anchor moves by w x lever for a rotation w; the distance changes by -n . that.
  J.template segment<3>(0) = -lever.cross(n).transpose();
  J.template segment<3>(3) = -n.transpose();
  J(6) = -n.dot(lever) / h.scale - (part.box || !radius_grows ? 0.0 : part.radius / h.scale);
  if (!joints)
    return;
  const BoneDofs dofs = bone_dofs(part.bone);
  for (int k = 0; k < dofs.count; ++k) {
    const auto d = static_cast<std::size_t>(dofs.dofs[static_cast<std::size_t>(k)]);
    J(7 + static_cast<int>(d)) = -n.dot(h.axis[d].cross(c.anchor - h.pivot[d]));
  }
}

/// Whether part `c` stands on the segment [0, stop] along the unit direction `dir` from the
/// camera (the origin).
[[nodiscard]] inline bool blocks_sight(const PosedHand& h, const FitPart& c,
                                       const Eigen::Vector3d& dir, double stop) {
  // A part whose sphere the sight line misses cannot stand on it.
  const double along = std::clamp(c.centre.dot(dir), 0.0, stop);
  if ((c.centre - along * dir).squaredNorm() > c.bound * c.bound)
    return false;
  if (c.box) {
    const Eigen::Vector3d o = h.R.transpose() * (-c.a), v = h.R.transpose() * dir;
    double lo = 0.0, hi = stop;
    for (int k = 0; k < 3 && lo <= hi; ++k) {
      if (std::abs(v[k]) < 1e-12) {
        if (std::abs(o[k]) > c.half[k])
          hi = -1.0;
        continue;
      }
      double t0 = (-c.half[k] - o[k]) / v[k], t1 = (c.half[k] - o[k]) / v[k];
      if (t0 > t1)
        std::swap(t0, t1);
      lo = std::max(lo, t0);
      hi = std::min(hi, t1);
    }
    return lo <= hi;
  }
  // Closest approach of the ray segment [0, stop] dir and the capsule's axis.
  const Eigen::Vector3d ab = c.b - c.a;
  const double a11 = 1.0, a12 = -dir.dot(ab), a22 = ab.squaredNorm();
  const double b1 = dir.dot(c.a), b2 = -ab.dot(c.a);
  const double det = a11 * a22 - a12 * a12;
  double s = det > 1e-14 ? (b1 * a22 - a12 * b2) / det : b1;
  s = std::clamp(s, 0.0, stop);
  double u = a22 > 0.0 ? std::clamp((s * dir - c.a).dot(ab) / a22, 0.0, 1.0) : 0.0;
  s = std::clamp((c.a + u * ab).dot(dir), 0.0, stop);
  return (s * dir - (c.a + u * ab)).norm() < c.radius;
}

/// Whether the segment from the camera (the origin) to `m` passes through a part other than
/// `self` before it reaches m: m is hidden from the camera by the hand itself.
[[nodiscard]] inline bool occluded(const PosedHand& h, std::size_t self, const Eigen::Vector3d& m) {
  const double reach = m.norm();
  if (!(reach > 0.0))
    return false;
  const Eigen::Vector3d dir = m / reach;
  const double stop = reach - 0.002;  // a part's own surface does not hide it
  if (h.parts.size() <= 64) {
    for (std::uint64_t bits = h.parts[self].hiders; bits != 0; bits &= bits - 1) {
      if (blocks_sight(h, h.parts[static_cast<std::size_t>(std::countr_zero(bits))], dir, stop))
        return true;
    }
    return false;
  }
  for (std::size_t i = 0; i < h.parts.size(); ++i) {
    if (i != self && blocks_sight(h, h.parts[i], dir, stop))
      return true;
  }
  return false;
}

}  // namespace detail
}  // namespace handpose
