// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

// The 26-DoF kinematic hand: its dimensions, joint positions and 21 keypoints, handedness,
// and its surface as parts (boxes, capsules, ellipsoids). Needs only Eigen: the simulator
// (synth/) renders it, the fit will fit it.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <handpose/model/hand_pose.hpp>

namespace handpose {

/// Which hand: a left hand is the mirrored right hand.
enum class Handedness : int { right = 0, left = 1 };

/// "right" or "left".
[[nodiscard]] inline const char* handedness_name(Handedness h) noexcept {
  return h == Handedness::left ? "left" : "right";
}

/// The number of keypoints of HandJoints::keypoints().
inline constexpr int keypoint_count = 21;

/// The keypoints' names in their order: "wrist", "thumb_cmc", "thumb_mcp", "thumb_ip",
/// "thumb_tip", then "index_mcp", "index_pip", "index_dip", "index_tip" and the same for
/// middle, ring and little.
[[nodiscard]] inline const std::array<const char*, keypoint_count>& keypoint_names() {
  static constexpr std::array<const char*, keypoint_count> names = {
      "wrist",      "thumb_cmc",  "thumb_mcp", "thumb_ip",   "thumb_tip",  "index_mcp",
      "index_pip",  "index_dip",  "index_tip", "middle_mcp", "middle_pip", "middle_dip",
      "middle_tip", "ring_mcp",   "ring_pip",  "ring_dip",   "ring_tip",   "little_mcp",
      "little_pip", "little_dip", "little_tip"};
  return names;
}

/// Joint positions of a posed hand [m], in the hand frame (or wherever the pose was placed).
struct HandJoints {
  Eigen::Vector3d wrist, palm_centre, elbow;
  /// Fingers index, middle, ring, little: MCP, PIP, DIP, tip.
  std::array<std::array<Eigen::Vector3d, 4>, 4> fingers;
  /// Thumb: CMC, MCP, IP, tip.
  std::array<Eigen::Vector3d, 4> thumb;

  /// Every joint in a fixed order: wrist, palm centre, the fingers' 16 (index MCP first),
  /// the thumb's 4: 22 points (the elbow is not a hand joint).
  [[nodiscard]] std::vector<Eigen::Vector3d> all() const {
    std::vector<Eigen::Vector3d> v{wrist, palm_centre};
    for (const auto& f : fingers)
      v.insert(v.end(), f.begin(), f.end());
    v.insert(v.end(), thumb.begin(), thumb.end());
    return v;
  }
  /// The 21 keypoints in the common order (keypoint_names()): wrist; thumb CMC, MCP, IP, tip;
  /// then index, middle, ring, little: MCP, PIP, DIP, tip.
  [[nodiscard]] std::array<Eigen::Vector3d, keypoint_count> keypoints() const {
    std::array<Eigen::Vector3d, keypoint_count> k;
    k[0] = wrist;
    for (std::size_t i = 0; i < 4; ++i)
      k[1 + i] = thumb[i];
    for (std::size_t f = 0; f < 4; ++f) {
      for (std::size_t i = 0; i < 4; ++i)
        k[5 + 4 * f + i] = fingers[f][i];
    }
    return k;
  }
  /// The same joints mirrored across the hand's y-z plane (x -> -x): a left hand's from a
  /// right hand's, in the hand frame.
  [[nodiscard]] HandJoints mirrored() const {
    HandJoints j = *this;
    const auto flip = [](Eigen::Vector3d& p) { p.x() = -p.x(); };
    flip(j.wrist);
    flip(j.palm_centre);
    flip(j.elbow);
    for (auto& f : j.fingers) {
      for (auto& p : f)
        flip(p);
    }
    for (auto& p : j.thumb)
      flip(p);
    return j;
  }
  [[nodiscard]] HandJoints transformed(const Eigen::Isometry3d& T) const {
    HandJoints j = *this;
    j.wrist = T * wrist;
    j.palm_centre = T * palm_centre;
    j.elbow = T * elbow;
    for (auto& f : j.fingers) {
      for (auto& p : f)
        p = T * p;
    }
    for (auto& p : j.thumb)
      p = T * p;
    return j;
  }
};

/// The hand's rigid bones, which its surface parts ride on: 0 the palm, 1 the forearm, then
/// the fingers' phalanges (proximal, middle, distal; index to little) and the thumb's
/// metacarpal, proximal and distal phalanx.
inline constexpr int bone_count = 17;
inline constexpr int palm_bone = 0;
inline constexpr int forearm_bone = 1;
/// Bone of a finger's phalanx: finger 0 index .. 3 little, segment 0 proximal .. 2 distal.
[[nodiscard]] constexpr int finger_bone(int finger, int segment) noexcept {
  return 2 + 3 * finger + segment;
}
/// Bone of the thumb's segment 0 metacarpal .. 2 distal phalanx.
[[nodiscard]] constexpr int thumb_bone(int segment) noexcept {
  return 14 + segment;
}

/// The DoFs that move a bone relative to the palm, from the palm outwards (at most 7).
struct BoneDofs {
  std::array<Dof, 7> dofs{};
  int count = 0;
};
[[nodiscard]] inline BoneDofs bone_dofs(int bone) {
  BoneDofs b;
  const auto add = [&b](Dof d) { b.dofs[static_cast<std::size_t>(b.count++)] = d; };
  if (bone == forearm_bone) {
    add(Dof::wrist_flexion);
    add(Dof::wrist_deviation);
    add(Dof::wrist_pronation);
  } else if (bone >= finger_bone(0, 0) && bone < thumb_bone(0)) {
    const int f = (bone - finger_bone(0, 0)) / 3, seg = (bone - finger_bone(0, 0)) % 3;
    const int first = static_cast<int>(Dof::index_mcp_flexion) + 4 * f;
    for (int k = 0; k < 2 + seg; ++k)
      add(static_cast<Dof>(first + k));
  } else if (bone >= thumb_bone(0) && bone < bone_count) {
    const int seg = bone - thumb_bone(0);
    const int n = std::array<int, 3>{3, 6, 7}[static_cast<std::size_t>(seg)];
    for (int k = 0; k < n; ++k)
      add(static_cast<Dof>(static_cast<int>(Dof::thumb_cmc_flexion) + k));
  }
  return b;
}

/// A posed hand's joints and, per DoF, the axis its joint turns about and the pivot on it, in
/// the hand frame: a point p of a bone that the DoF moves moves by axis x (p - pivot) per
/// radian. This is what the fit's analytic Jacobians are made of.
struct HandKinematics {
  HandJoints joints;
  std::array<Eigen::Vector3d, dof_count> axis;   ///< unit
  std::array<Eigen::Vector3d, dof_count> pivot;  ///< [m]
};

/// A part of the hand's surface in the hand frame: a capsule (the segment a-b swept by
/// `radius`), or a box or an ellipsoid centred at `a` with the hand frame's axes and half
/// extents `half`.
struct HandPart {
  enum class Shape : int { box, capsule, ellipsoid };
  Shape shape = Shape::capsule;
  Eigen::Vector3d a = Eigen::Vector3d::Zero();     ///< [m] a capsule's first end, a centre
  Eigen::Vector3d b = Eigen::Vector3d::Zero();     ///< [m] a capsule's second end
  double radius = 0.0;                             ///< [m] a capsule's radius
  Eigen::Vector3d half = Eigen::Vector3d::Zero();  ///< [m] a box's or ellipsoid's half extents
  bool forearm = false;                            ///< the forearm's part, not the hand's
  int bone = 0;  ///< the bone it rides on (hand_bone(), bone_dofs())

  [[nodiscard]] static HandPart capsule(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                        double r, int bone = 0) {
    return {Shape::capsule, a, b, r, Eigen::Vector3d::Zero(), false, bone};
  }
  [[nodiscard]] static HandPart box(const Eigen::Vector3d& centre, const Eigen::Vector3d& half) {
    return {Shape::box, centre, centre, 0.0, half, false, 0};
  }
  [[nodiscard]] static HandPart ellipsoid(const Eigen::Vector3d& centre,
                                          const Eigen::Vector3d& half) {
    return {Shape::ellipsoid, centre, centre, 0.0, half, false, 0};
  }
  /// The part mirrored across the hand's y-z plane (x -> -x).
  [[nodiscard]] HandPart mirrored() const {
    HandPart p = *this;
    p.a.x() = -p.a.x();
    p.b.x() = -p.b.x();
    return p;
  }
};

/// Dimensions of the primitive hand [m]. Defaults: an adult hand of about the 50th percentile
/// (palm length 105, breadth 85, thickness 30 mm; phalanx lengths as below), from the
/// anthropometric tables of Greiner 1991 (US Army hand survey, "Hand anthropometry of U.S.
/// Army personnel") and the phalanx proportions of Buryanov & Kotiuk 2010 ("Proportions of
/// hand segments"), rounded to the millimetre.
struct HandDimensions {
  double palm_length = 0.105;  ///< wrist to the middle finger's MCP, along the hand's axis
  double palm_width = 0.085;   ///< across the MCPs of index to little
  double palm_thickness = 0.030;
  /// Proximal, middle, distal phalanx lengths: index, middle, ring, little.
  std::array<std::array<double, 3>, 4> phalanges{
      {{0.040, 0.023, 0.018}, {0.045, 0.027, 0.019}, {0.041, 0.026, 0.019}, {0.032, 0.018, 0.017}}};
  /// Radii of the proximal phalanges (the middle and distal ones taper to 90% and 80%).
  std::array<double, 4> finger_radius{0.0095, 0.0100, 0.0090, 0.0080};
  /// Thumb: metacarpal, proximal, distal lengths; radius.
  std::array<double, 3> thumb{0.046, 0.032, 0.027};
  double thumb_radius = 0.0105;
  double forearm_length = 0.25;  ///< the part of the forearm modelled (wrist to cut)
  double forearm_radius = 0.030;
  double scale = 1.0;  ///< multiplies every length: smaller or larger hands

  void validate() const {
    const auto pos = [](double v) { return v > 0.0 && std::isfinite(v); };
    bool ok = pos(palm_length) && pos(palm_width) && pos(palm_thickness) && pos(thumb_radius) &&
              pos(forearm_length) && pos(forearm_radius) && pos(scale);
    for (const auto& f : phalanges) {
      for (const double l : f)
        ok = ok && pos(l);
    }
    for (const double r : finger_radius)
      ok = ok && pos(r);
    for (const double l : thumb)
      ok = ok && pos(l);
    if (!ok)
      throw std::invalid_argument("HandDimensions: every length, radius and the scale must be > 0");
  }
};

/// The kinematic primitive hand. Hand frame: origin at the palm's centre, +y from the wrist
/// towards the middle finger, +z out of the palm (the side the palm faces), +x towards the
/// thumb (radial side) of a right hand, so x = y x z; a left hand is the mirror image (its
/// thumb towards -x), the same angles bending it the same way. The canonical view has the palm
/// facing the camera with the fingers up: T_camera_hand = [diag(1, -1, -1), (0, 0, d)].
class HandModel {
 public:
  explicit HandModel(HandDimensions dims = {}, JointLimits limits = JointLimits::standard(),
                     Handedness handedness = Handedness::right)
      : d_(dims), limits_(limits), handedness_(handedness) {
    d_.validate();
  }

  [[nodiscard]] const HandDimensions& dimensions() const noexcept { return d_; }
  [[nodiscard]] const JointLimits& limits() const noexcept { return limits_; }
  [[nodiscard]] Handedness handedness() const noexcept { return handedness_; }

  /// The pose made valid: angles outside the limits are clamped (and listed in `clamped`).
  [[nodiscard]] HandPose valid(const HandPose& p, std::vector<Dof>* clamped = nullptr) const {
    return p.clamped(limits_, clamped);
  }

  /// Joint positions of the pose (clamped into the limits first), in the hand frame.
  [[nodiscard]] HandJoints joints(const HandPose& pose) const {
    const HandJoints j = solve(valid(pose)).j;
    return handedness_ == Handedness::left ? j.mirrored() : j;
  }

  /// Joint positions, and every DoF's axis and pivot, of the pose (clamped into the limits
  /// first), in the hand frame; a left hand's mirrored.
  [[nodiscard]] HandKinematics kinematics(const HandPose& pose) const {
    const Solved s = solve(valid(pose));
    HandKinematics k{s.j, s.axis, s.pivot};
    if (handedness_ == Handedness::left) {
      // A mirror turns rotations the other way: the axis of a mirrored joint is -M axis.
      k.joints = s.j.mirrored();
      for (std::size_t d = 0; d < k.axis.size(); ++d) {
        k.axis[d] = Eigen::Vector3d(k.axis[d].x(), -k.axis[d].y(), -k.axis[d].z());
        k.pivot[d].x() = -k.pivot[d].x();
      }
    }
    return k;
  }

  /// The hand's surface as parts in the hand frame (a box and capsules for the palm, an
  /// ellipsoid for the thenar eminence, a capsule per phalanx, the forearm's capsule last when
  /// asked for); the pose is clamped into the limits first. A left hand's is the mirror image.
  [[nodiscard]] std::vector<HandPart> surface(const HandPose& pose,
                                              bool with_forearm = true) const {
    std::vector<HandPart> out;
    surface_into(pose, with_forearm, out);
    return out;
  }
  /// surface() into `out` (cleared first; its capacity is kept, so a caller that reuses it
  /// allocates nothing).
  void surface_into(const HandPose& pose, bool with_forearm, std::vector<HandPart>& out) const {
    const Solved s = solve(valid(pose));
    out.clear();
    const double k = d_.scale;
    // Palm: a box with rounded sides (capsules along its two long edges), within
    // [-width/2, width/2] x [-length/2, length/2] x [-thickness/2, thickness/2].
    const double t = d_.palm_thickness * k / 2;
    const double hw = d_.palm_width * k / 2;
    const double hl = d_.palm_length * k / 2;
    out.push_back(HandPart::box(Eigen::Vector3d::Zero(), {hw - t * 0.6, hl, t}));
    out.push_back(HandPart::capsule({hw - t, -hl + t, 0.0}, {hw - t, hl - t, 0.0}, t));
    out.push_back(HandPart::capsule({-hw + t, -hl + t, 0.0}, {-hw + t, hl - t, 0.0}, t));
    // The thenar eminence (the thumb's muscle) bulging the palm on the thumb side.
    out.push_back(
        HandPart::ellipsoid({hw * 0.45, -hl * 0.35, t * 0.35}, {hw * 0.45, hl * 0.5, t * 0.9}));
    for (int f = 0; f < 4; ++f) {
      const auto& pts = s.j.fingers[static_cast<std::size_t>(f)];
      const double r0 = d_.finger_radius[static_cast<std::size_t>(f)] * k;
      const std::array<double, 3> r{r0, r0 * 0.9, r0 * 0.8};
      for (int seg = 0; seg < 3; ++seg) {
        const auto a = pts[static_cast<std::size_t>(seg)];
        const auto b = pts[static_cast<std::size_t>(seg) + 1];
        // The tip segment ends one radius short of the tip point (the capsule's cap reaches it).
        const Eigen::Vector3d e = seg == 2 ? Eigen::Vector3d(b - (b - a).normalized() * r[2]) : b;
        out.push_back(
            HandPart::capsule(a, e, r[static_cast<std::size_t>(seg)], finger_bone(f, seg)));
      }
    }
    const double tr = d_.thumb_radius * k;
    const std::array<double, 3> thr{tr * 1.25, tr, tr * 0.9};
    for (int seg = 0; seg < 3; ++seg) {
      const auto a = s.j.thumb[static_cast<std::size_t>(seg)];
      const auto b = s.j.thumb[static_cast<std::size_t>(seg) + 1];
      const Eigen::Vector3d e = seg == 2 ? Eigen::Vector3d(b - (b - a).normalized() * thr[2]) : b;
      out.push_back(HandPart::capsule(a, e, thr[static_cast<std::size_t>(seg)], thumb_bone(seg)));
    }
    if (with_forearm) {
      HandPart arm = HandPart::capsule(
          s.j.wrist + (s.j.elbow - s.j.wrist).normalized() * d_.forearm_radius * k, s.j.elbow,
          d_.forearm_radius * k, forearm_bone);
      arm.forearm = true;
      out.push_back(arm);
    }
    if (handedness_ == Handedness::left) {
      for (auto& p : out)
        p = p.mirrored();
    }
  }

 private:
  struct Solved {
    HandJoints j;
    std::array<Eigen::Vector3d, dof_count> axis, pivot;
  };

  static Eigen::Matrix3d rx(double a) {
    return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix();
  }
  static Eigen::Matrix3d ry(double a) {
    return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix();
  }
  static Eigen::Matrix3d rz(double a) {
    return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  }

  static void record(Solved& s, Dof d, const Eigen::Vector3d& axis, const Eigen::Vector3d& pivot) {
    s.axis[static_cast<std::size_t>(d)] = axis;
    s.pivot[static_cast<std::size_t>(d)] = pivot;
  }

  [[nodiscard]] Solved solve(const HandPose& p) const {
    Solved s;
    const double hl = d_.palm_length * d_.scale / 2;
    s.j.palm_centre = Eigen::Vector3d::Zero();
    s.j.wrist = {0.0, -hl, 0.0};
    solve_wrist(p, s);
    for (int f = 0; f < 4; ++f)
      solve_finger(p, f, s);
    solve_thumb(p, s);
    return s;
  }

  /// The forearm's end (the elbow) and the wrist's DoFs.
  void solve_wrist(const HandPose& p, Solved& s) const {
    HandJoints& j = s.j;
    // The palm turns on the forearm: R_forearm_palm = Rx(flexion) Rz(-deviation), so in the
    // hand frame the forearm points along R_forearm_palm^T (0, -1, 0).
    const Eigen::Matrix3d R_fa =
        (rx(p[Dof::wrist_flexion]) * rz(-p[Dof::wrist_deviation])).transpose();
    j.elbow = j.wrist + R_fa * Eigen::Vector3d(0.0, -d_.forearm_length * d_.scale, 0.0);
    // R_fa = Rz(deviation) Rx(-flexion): deviation turns about z, flexion about -Rz x.
    record(s, Dof::wrist_deviation, Eigen::Vector3d::UnitZ(), j.wrist);
    record(s, Dof::wrist_flexion, -(rz(p[Dof::wrist_deviation]) * Eigen::Vector3d::UnitX()),
           j.wrist);
    record(s, Dof::wrist_pronation, (j.elbow - j.wrist).normalized(), j.wrist);
  }

  /// Finger f's joints (0 index .. 3 little) and its DoFs.
  void solve_finger(const HandPose& p, int f, Solved& s) const {
    const double k = d_.scale;
    const double hl = d_.palm_length * k / 2;
    const double hw = d_.palm_width * k / 2;
    // Finger bases along the knuckle line (the middle MCP highest), index on the thumb side.
    const std::array<double, 4> base_x{0.70 * hw, 0.23 * hw, -0.23 * hw, -0.70 * hw};
    const std::array<double, 4> base_y{hl * 0.96, hl, hl * 0.95, hl * 0.84};
    const auto fi = static_cast<std::size_t>(f);
    const int b = static_cast<int>(Dof::index_mcp_flexion) + 4 * f;
    const double flex = p[static_cast<Dof>(b)];
    const double abd = p[static_cast<Dof>(b + 1)];
    const double pip = p[static_cast<Dof>(b + 2)];
    const double dip = p[static_cast<Dof>(b + 3)];
    // A slight natural fan: fingers point away from the middle finger a little.
    const double fan = std::array<double, 4>{0.06, 0.0, -0.06, -0.14}[fi];
    // Flexion rotates y towards +z (about +x); abduction towards the thumb (+x) is about -z.
    Eigen::Matrix3d R = rz(-(abd + fan)) * rx(flex);
    Eigen::Vector3d at(base_x[fi], base_y[fi], 0.0);
    s.j.fingers[fi][0] = at;
    record(s, static_cast<Dof>(b + 1), -Eigen::Vector3d::UnitZ(), at);
    record(s, static_cast<Dof>(b), rz(-(abd + fan)) * Eigen::Vector3d::UnitX(), at);
    const std::array<double, 3> bend{0.0, pip, dip};
    for (int seg = 0; seg < 3; ++seg) {
      if (seg > 0)
        record(s, static_cast<Dof>(b + 1 + seg), R * Eigen::Vector3d::UnitX(), at);
      R = R * rx(bend[static_cast<std::size_t>(seg)]);
      at = at + R * Eigen::Vector3d(0.0, d_.phalanges[fi][static_cast<std::size_t>(seg)] * k, 0.0);
      s.j.fingers[fi][static_cast<std::size_t>(seg) + 1] = at;
    }
  }

  /// The thumb's joints and its DoFs.
  void solve_thumb(const HandPose& p, Solved& s) const {
    const double k = d_.scale;
    const double hl = d_.palm_length * k / 2;
    const double hw = d_.palm_width * k / 2;
    HandJoints& j = s.j;
    // Thumb: the CMC sits low on the thumb side of the palm. With every thumb angle zero the
    // metacarpal points up and out at 35 deg from the palm's axis, in the palm's plane.
    j.thumb[0] = {hw * 0.55, -hl * 0.72, 0.0};
    // CMC flexion swings it across the palm (about z, towards the little finger), abduction
    // lifts it out of the palm's plane (towards +z), the roll turns it about its own axis.
    Eigen::Matrix3d R = rz(-0.61) * rz(p[Dof::thumb_cmc_flexion]) *
                        rx(p[Dof::thumb_cmc_abduction]) * ry(-p[Dof::thumb_cmc_roll]);
    {
      const Eigen::Matrix3d Rf = rz(-0.61) * rz(p[Dof::thumb_cmc_flexion]);
      record(s, Dof::thumb_cmc_flexion, Eigen::Vector3d::UnitZ(), j.thumb[0]);
      record(s, Dof::thumb_cmc_abduction, Rf * Eigen::Vector3d::UnitX(), j.thumb[0]);
      record(s, Dof::thumb_cmc_roll,
             -(Rf * rx(p[Dof::thumb_cmc_abduction]) * Eigen::Vector3d::UnitY()), j.thumb[0]);
    }
    Eigen::Vector3d at = j.thumb[0] + R * Eigen::Vector3d(0.0, d_.thumb[0] * k, 0.0);
    j.thumb[1] = at;
    {
      const Eigen::Matrix3d Ra = R * rz(p[Dof::thumb_mcp_abduction]);
      record(s, Dof::thumb_mcp_abduction, R * Eigen::Vector3d::UnitZ(), at);
      record(s, Dof::thumb_mcp_roll, Ra * Eigen::Vector3d::UnitY(), at);
      record(s, Dof::thumb_mcp_flexion, Ra * ry(p[Dof::thumb_mcp_roll]) * Eigen::Vector3d::UnitX(),
             at);
    }
    R = R * rz(p[Dof::thumb_mcp_abduction]) * ry(p[Dof::thumb_mcp_roll]) *
        rx(p[Dof::thumb_mcp_flexion]);
    at = at + R * Eigen::Vector3d(0.0, d_.thumb[1] * k, 0.0);
    j.thumb[2] = at;
    record(s, Dof::thumb_ip, R * Eigen::Vector3d::UnitX(), at);
    R = R * rx(p[Dof::thumb_ip]);
    j.thumb[3] = at + R * Eigen::Vector3d(0.0, d_.thumb[2] * k, 0.0);
  }

  HandDimensions d_;
  JointLimits limits_;
  Handedness handedness_ = Handedness::right;
};

}  // namespace handpose
