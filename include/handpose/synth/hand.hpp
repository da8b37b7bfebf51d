// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <handpose/synth/primitives.hpp>

namespace handpose::synth {

/// The 26 degrees of freedom of the hand (the paper's: 4 x 4 for the fingers, 7 for the thumb,
/// 3 for the palm's rotation on the forearm). Angles in radians; HandPose stores them in this
/// order. Flexion bends towards the palm; abduction is positive towards the thumb (radial).
enum class Dof : int {
  wrist_flexion = 0,  ///< palm about its x axis relative to the forearm (+ towards the palm)
  wrist_deviation,    ///< about the palm normal (+ radial, towards the thumb)
  wrist_pronation,    ///< the forearm's roll about its axis (invisible on a round forearm)
  // Four fingers, 4 each: MCP flexion, MCP abduction, PIP flexion, DIP flexion.
  index_mcp_flexion,
  index_mcp_abduction,
  index_pip,
  index_dip,
  middle_mcp_flexion,
  middle_mcp_abduction,
  middle_pip,
  middle_dip,
  ring_mcp_flexion,
  ring_mcp_abduction,
  ring_pip,
  ring_dip,
  little_mcp_flexion,
  little_mcp_abduction,
  little_pip,
  little_dip,
  // The thumb, 7: the carpometacarpal (CMC) joint swings the metacarpal across the palm
  // (flexion) and away from it (abduction) and rolls it about its own axis (the opposition
  // roll); the MCP joint flexes, abducts and rolls a little; the IP joint flexes.
  thumb_cmc_flexion,
  thumb_cmc_abduction,
  thumb_cmc_roll,
  thumb_mcp_flexion,
  thumb_mcp_abduction,
  thumb_mcp_roll,
  thumb_ip,
};
inline constexpr int dof_count = 26;

/// Joint limits [rad] per DoF: the paper's for the fingers (0 <= MCP flexion <= 90 deg,
/// 0 <= PIP <= 110, 0 <= DIP <= 90, -15 <= MCP abduction <= 15); the thumb's and the wrist's from
/// the ranges of motion in Hume et al. 1990 and Lee & Kunii ("Constraint-based hand animation",
/// 1993), rounded.
struct JointLimits {
  std::array<double, dof_count> lo{}, hi{};
  [[nodiscard]] static JointLimits standard() {
    constexpr double deg = std::numbers::pi / 180.0;
    JointLimits L;
    const auto set = [&](Dof d, double lo, double hi) {
      L.lo[static_cast<std::size_t>(d)] = lo * deg;
      L.hi[static_cast<std::size_t>(d)] = hi * deg;
    };
    set(Dof::wrist_flexion, -70, 80);
    set(Dof::wrist_deviation, -30, 20);
    set(Dof::wrist_pronation, -90, 90);
    for (int f = 0; f < 4; ++f) {
      const int b = static_cast<int>(Dof::index_mcp_flexion) + 4 * f;
      set(static_cast<Dof>(b), 0, 90);
      set(static_cast<Dof>(b + 1), -15, 15);
      set(static_cast<Dof>(b + 2), 0, 110);
      set(static_cast<Dof>(b + 3), 0, 90);
    }
    set(Dof::thumb_cmc_flexion, -20, 60);
    set(Dof::thumb_cmc_abduction, 0, 80);
    set(Dof::thumb_cmc_roll, -20, 60);
    set(Dof::thumb_mcp_flexion, -10, 60);
    set(Dof::thumb_mcp_abduction, -15, 15);
    set(Dof::thumb_mcp_roll, -10, 10);
    set(Dof::thumb_ip, -10, 80);
    return L;
  }
};

/// Name of a DoF ("index_pip", ...).
[[nodiscard]] inline const char* dof_name(Dof d) {
  static constexpr std::array<const char*, dof_count> names = {
      "wrist_flexion",        "wrist_deviation", "wrist_pronation",   "index_mcp_flexion",
      "index_mcp_abduction",  "index_pip",       "index_dip",         "middle_mcp_flexion",
      "middle_mcp_abduction", "middle_pip",      "middle_dip",        "ring_mcp_flexion",
      "ring_mcp_abduction",   "ring_pip",        "ring_dip",          "little_mcp_flexion",
      "little_mcp_abduction", "little_pip",      "little_dip",        "thumb_cmc_flexion",
      "thumb_cmc_abduction",  "thumb_cmc_roll",  "thumb_mcp_flexion", "thumb_mcp_abduction",
      "thumb_mcp_roll",       "thumb_ip"};
  return names[static_cast<std::size_t>(d)];
}

/// A hand pose: the 26 joint angles. Where the hand is (T_camera_hand) is separate: the
/// pose shapes the hand in its own frame.
struct HandPose {
  std::array<double, dof_count> angles{};  ///< [rad], in Dof order

  [[nodiscard]] double& operator[](Dof d) { return angles[static_cast<std::size_t>(d)]; }
  [[nodiscard]] double operator[](Dof d) const { return angles[static_cast<std::size_t>(d)]; }

  /// The DoFs outside `limits` (empty when the pose is within them).
  [[nodiscard]] std::vector<Dof> violations(
      const JointLimits& limits = JointLimits::standard()) const {
    std::vector<Dof> out;
    for (int k = 0; k < dof_count; ++k) {
      const auto i = static_cast<std::size_t>(k);
      if (!(angles[i] >= limits.lo[i] - 1e-12 && angles[i] <= limits.hi[i] + 1e-12))
        out.push_back(static_cast<Dof>(k));
    }
    return out;
  }
  /// The pose with every angle clamped into `limits`; `clamped` (if given) gets the DoFs moved.
  [[nodiscard]] HandPose clamped(const JointLimits& limits = JointLimits::standard(),
                                 std::vector<Dof>* clamped = nullptr) const {
    HandPose p = *this;
    for (int k = 0; k < dof_count; ++k) {
      const auto i = static_cast<std::size_t>(k);
      const double c = std::isfinite(angles[i]) ? std::clamp(angles[i], limits.lo[i], limits.hi[i])
                                                : (limits.lo[i] + limits.hi[i]) / 2;
      if (c != angles[i] && clamped != nullptr)
        clamped->push_back(static_cast<Dof>(k));
      p.angles[i] = c;
    }
    return p;
  }
  /// Linear blend of the angles (1 - s) a + s b: for scripted motions.
  [[nodiscard]] static HandPose blend(const HandPose& a, const HandPose& b, double s) {
    HandPose p;
    for (std::size_t i = 0; i < p.angles.size(); ++i)
      p.angles[i] = (1.0 - s) * a.angles[i] + s * b.angles[i];
    return p;
  }

  /// The distinct named poses (one name each; the template set has one template per name).
  [[nodiscard]] static const std::vector<std::string>& names();
  /// A named pose: "palm", "fist", "gun", "approach_1" .. "approach_3", "grasp_ball",
  /// "grasp_bottle", "pointing", "victory", "thumbs_up", "ok", "pinch", "count_3", "count_4",
  /// and the aliases "count_1" (= pointing), "count_2" (= victory), "count_5" (= palm): counting
  /// index first, the other counts are poses named already. All lie within
  /// JointLimits::standard().
  /// @throws std::invalid_argument for an unknown name (the message lists the known ones)
  [[nodiscard]] static HandPose named(std::string_view name);
};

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

/// The kinematic primitive hand (a right hand). Hand frame: origin at the palm's centre, +y
/// from the wrist towards the middle finger, +z out of the palm (the side the palm faces),
/// +x towards the thumb (radial side), so x = y x z. The canonical view has the palm facing
/// the camera with the fingers up: T_camera_hand = [diag(1, -1, -1), (0, 0, d)].
class HandModel {
 public:
  explicit HandModel(HandDimensions dims = {}, JointLimits limits = JointLimits::standard())
      : d_(dims), limits_(limits) {
    d_.validate();
  }

  [[nodiscard]] const HandDimensions& dimensions() const noexcept { return d_; }
  [[nodiscard]] const JointLimits& limits() const noexcept { return limits_; }

  /// The pose made valid: angles outside the limits are clamped (and listed in `clamped`).
  [[nodiscard]] HandPose valid(const HandPose& p, std::vector<Dof>* clamped = nullptr) const {
    return p.clamped(limits_, clamped);
  }

  /// Joint positions of the pose (clamped into the limits first), in the hand frame.
  [[nodiscard]] HandJoints joints(const HandPose& pose) const { return solve(valid(pose)).j; }

  /// The hand as primitives in the hand frame, labelled hand (and the forearm arm); the pose
  /// is clamped into the limits first.
  [[nodiscard]] Scene primitives(const HandPose& pose, bool with_forearm = true) const {
    const Solved s = solve(valid(pose));
    Scene out;
    const double k = d_.scale;
    const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
    // Palm: a box with rounded sides (capsules along its two long edges), within
    // [-width/2, width/2] x [-length/2, length/2] x [-thickness/2, thickness/2].
    const double t = d_.palm_thickness * k / 2;
    const double hw = d_.palm_width * k / 2;
    const double hl = d_.palm_length * k / 2;
    out.add(Primitive::box(Eigen::Vector3d::Zero(), I, {hw - t * 0.6, hl, t}, Label::hand));
    out.add(Primitive::capsule({hw - t, -hl + t, 0.0}, {hw - t, hl - t, 0.0}, t, Label::hand));
    out.add(Primitive::capsule({-hw + t, -hl + t, 0.0}, {-hw + t, hl - t, 0.0}, t, Label::hand));
    // The thenar eminence (the thumb's muscle) bulging the palm on the thumb side.
    out.add(Primitive::ellipsoid({hw * 0.45, -hl * 0.35, t * 0.35}, I,
                                 {hw * 0.45, hl * 0.5, t * 0.9}, Label::hand));
    for (int f = 0; f < 4; ++f) {
      const auto& pts = s.j.fingers[static_cast<std::size_t>(f)];
      const double r0 = d_.finger_radius[static_cast<std::size_t>(f)] * k;
      const std::array<double, 3> r{r0, r0 * 0.9, r0 * 0.8};
      for (int seg = 0; seg < 3; ++seg) {
        const auto a = pts[static_cast<std::size_t>(seg)];
        const auto b = pts[static_cast<std::size_t>(seg) + 1];
        // The tip segment ends one radius short of the tip point (the capsule's cap reaches it).
        const Eigen::Vector3d e = seg == 2 ? Eigen::Vector3d(b - (b - a).normalized() * r[2]) : b;
        out.add(Primitive::capsule(a, e, r[static_cast<std::size_t>(seg)], Label::hand));
      }
    }
    const double tr = d_.thumb_radius * k;
    const std::array<double, 3> thr{tr * 1.25, tr, tr * 0.9};
    for (int seg = 0; seg < 3; ++seg) {
      const auto a = s.j.thumb[static_cast<std::size_t>(seg)];
      const auto b = s.j.thumb[static_cast<std::size_t>(seg) + 1];
      const Eigen::Vector3d e = seg == 2 ? Eigen::Vector3d(b - (b - a).normalized() * thr[2]) : b;
      out.add(Primitive::capsule(a, e, thr[static_cast<std::size_t>(seg)], Label::hand));
    }
    if (with_forearm) {
      out.add(Primitive::capsule(
          s.j.wrist + (s.j.elbow - s.j.wrist).normalized() * d_.forearm_radius * k, s.j.elbow,
          d_.forearm_radius * k, Label::arm));
    }
    return out;
  }

 private:
  struct Solved {
    HandJoints j;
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

  [[nodiscard]] Solved solve(const HandPose& p) const {
    const double k = d_.scale;
    Solved s;
    HandJoints& j = s.j;
    const double hl = d_.palm_length * k / 2;
    const double hw = d_.palm_width * k / 2;
    j.palm_centre = Eigen::Vector3d::Zero();
    j.wrist = {0.0, -hl, 0.0};
    // The palm turns on the forearm: R_forearm_palm = Rx(flexion) Rz(-deviation), so in the
    // hand frame the forearm points along R_forearm_palm^T (0, -1, 0).
    const Eigen::Matrix3d R_fa =
        (rx(p[Dof::wrist_flexion]) * rz(-p[Dof::wrist_deviation])).transpose();
    j.elbow = j.wrist + R_fa * Eigen::Vector3d(0.0, -d_.forearm_length * k, 0.0);
    // Finger bases along the knuckle line (the middle MCP highest), index on the thumb side.
    const std::array<double, 4> base_x{0.70 * hw, 0.23 * hw, -0.23 * hw, -0.70 * hw};
    const std::array<double, 4> base_y{hl * 0.96, hl, hl * 0.95, hl * 0.84};
    for (int f = 0; f < 4; ++f) {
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
      j.fingers[fi][0] = at;
      const std::array<double, 3> bend{0.0, pip, dip};
      for (int seg = 0; seg < 3; ++seg) {
        R = R * rx(bend[static_cast<std::size_t>(seg)]);
        at =
            at + R * Eigen::Vector3d(0.0, d_.phalanges[fi][static_cast<std::size_t>(seg)] * k, 0.0);
        j.fingers[fi][static_cast<std::size_t>(seg) + 1] = at;
      }
    }
    // Thumb: the CMC sits low on the thumb side of the palm. With every thumb angle zero the
    // metacarpal points up and out at 35 deg from the palm's axis, in the palm's plane.
    j.thumb[0] = {hw * 0.55, -hl * 0.72, 0.0};
    // CMC flexion swings it across the palm (about z, towards the little finger), abduction
    // lifts it out of the palm's plane (towards +z), the roll turns it about its own axis.
    Eigen::Matrix3d R = rz(-0.61) * rz(p[Dof::thumb_cmc_flexion]) *
                        rx(p[Dof::thumb_cmc_abduction]) * ry(-p[Dof::thumb_cmc_roll]);
    Eigen::Vector3d at = j.thumb[0] + R * Eigen::Vector3d(0.0, d_.thumb[0] * k, 0.0);
    j.thumb[1] = at;
    R = R * rz(p[Dof::thumb_mcp_abduction]) * ry(p[Dof::thumb_mcp_roll]) *
        rx(p[Dof::thumb_mcp_flexion]);
    at = at + R * Eigen::Vector3d(0.0, d_.thumb[1] * k, 0.0);
    j.thumb[2] = at;
    R = R * rx(p[Dof::thumb_ip]);
    j.thumb[3] = at + R * Eigen::Vector3d(0.0, d_.thumb[2] * k, 0.0);
    return s;
  }

  HandDimensions d_;
  JointLimits limits_;
};

/// The canonical view: the hand `distance` metres in front of the camera, palm facing it,
/// fingers up (the paper's template viewpoint, 1.8 m).
[[nodiscard]] inline Eigen::Isometry3d canonical_view(double distance = 1.8) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  T.translation() = Eigen::Vector3d(0.0, 0.0, distance);
  return T;
}

// --- Named poses ----------------------------------------------------------------------------

namespace detail {

/// A pose written in degrees: fingers {MCP flexion, MCP abduction, PIP, DIP} index to little,
/// thumb {CMC flexion, CMC abduction, CMC roll, MCP flexion, MCP abduction, MCP roll, IP}.
inline HandPose pose_deg(const std::array<std::array<double, 4>, 4>& fingers,
                         const std::array<double, 7>& thumb,
                         const std::array<double, 3>& wrist = {0.0, 0.0, 0.0}) {
  constexpr double deg = std::numbers::pi / 180.0;
  HandPose p;
  for (int k = 0; k < 3; ++k)
    p.angles[static_cast<std::size_t>(k)] = wrist[static_cast<std::size_t>(k)] * deg;
  for (std::size_t f = 0; f < 4; ++f) {
    for (std::size_t k = 0; k < 4; ++k)
      p.angles[3 + 4 * f + k] = fingers[f][k] * deg;
  }
  for (std::size_t k = 0; k < 7; ++k)
    p.angles[19 + k] = thumb[k] * deg;
  return p;
}

struct NamedPose {
  const char* name;
  HandPose pose;
};

inline const std::vector<NamedPose>& named_poses() {
  // Finger rows {MCP flexion, abduction, PIP, DIP}; thumb {CMC flex, abd, roll, MCP flex, abd,
  // roll, IP}. Curled: the fist's finger; folded: the thumb across the curled fingers; side:
  // the thumb straight and swung out from the index, as a gun's hammer and a thumbs-up show it
  // (held up, the fist's knuckle line upright, it points up, across the hand's axis).
  using F = std::array<double, 4>;
  using T = std::array<double, 7>;
  const F curled{85, 0, 100, 65};
  const F straight{0, 0, 0, 0};
  const T folded{20, 20, 60, 20, 0, 0, 80};
  const T open_thumb{-10, 15, 0, 0, 0, 0, 0};
  const T side_thumb{-20, 10, 0, 0, 0, 0, 5};
  const T ring_thumb{30, 30, 20, 0, 0, 0, 10};
  static const std::vector<NamedPose> poses{
      {"palm",
       pose_deg({F{0, 8, 0, 0}, F{0, 0, 0, 0}, F{0, -6, 0, 0}, F{0, -12, 0, 0}}, open_thumb)},
      {"fist", pose_deg({curled, curled, curled, curled}, folded)},
      {"gun", pose_deg({straight, curled, curled, curled}, side_thumb)},
      {"approach_1",
       pose_deg({F{15, 6, 15, 10}, F{15, 0, 15, 10}, F{15, -5, 15, 10}, F{15, -10, 15, 10}},
                {0, 30, 10, 5, 0, 0, 5})},
      {"approach_2",
       pose_deg({F{30, 6, 30, 20}, F{30, 0, 30, 20}, F{30, -5, 30, 20}, F{30, -10, 30, 20}},
                {5, 40, 25, 10, 0, 0, 10})},
      {"approach_3",
       pose_deg({F{45, 6, 45, 30}, F{45, 0, 45, 30}, F{45, -5, 45, 30}, F{45, -10, 45, 30}},
                {10, 50, 40, 15, 0, 0, 15})},
      {"grasp_ball",
       pose_deg({F{40, 10, 50, 30}, F{40, 0, 50, 30}, F{40, -8, 50, 30}, F{40, -15, 50, 30}},
                {15, 60, 45, 15, 0, 0, 15})},
      {"grasp_bottle",
       pose_deg({F{55, 0, 70, 40}, F{55, 0, 70, 40}, F{55, 0, 70, 40}, F{55, -5, 70, 40}},
                {30, 55, 50, 20, 0, 0, 20})},
      {"pointing", pose_deg({straight, curled, curled, curled}, folded)},
      {"victory", pose_deg({F{0, 12, 0, 0}, F{0, -10, 0, 0}, curled, curled}, folded)},
      {"thumbs_up", pose_deg({curled, curled, curled, curled}, side_thumb)},
      {"ok",
       pose_deg({F{45, 0, 60, 40}, F{0, 0, 0, 0}, F{0, -6, 0, 0}, F{0, -12, 0, 0}}, ring_thumb)},
      {"pinch", pose_deg({F{45, 0, 60, 40}, curled, curled, curled}, ring_thumb)},
      {"count_3", pose_deg({F{0, 10, 0, 0}, F{0, 0, 0, 0}, F{0, -8, 0, 0}, curled}, folded)},
      {"count_4", pose_deg({F{0, 8, 0, 0}, F{0, 0, 0, 0}, F{0, -6, 0, 0}, F{0, -12, 0, 0}},
                           {10, 20, 60, 60, 0, 0, 80})},
  };
  return poses;
}

/// Names that mean the same pose as another (counting on the fingers, index first).
inline const std::vector<std::pair<std::string, std::string>>& pose_aliases() {
  static const std::vector<std::pair<std::string, std::string>> a{
      {"count_1", "pointing"}, {"count_2", "victory"}, {"count_5", "palm"}};
  return a;
}

}  // namespace detail

inline const std::vector<std::string>& HandPose::names() {
  static const std::vector<std::string> n = [] {
    std::vector<std::string> v;
    for (const auto& p : detail::named_poses())
      v.emplace_back(p.name);
    return v;
  }();
  return n;
}

inline HandPose HandPose::named(std::string_view name) {
  for (const auto& [alias, of] : detail::pose_aliases()) {
    if (name == alias)
      return named(of);
  }
  for (const auto& p : detail::named_poses()) {
    if (name == p.name)
      return p.pose;
  }
  std::string known;
  for (const auto& p : detail::named_poses())
    known += std::string(known.empty() ? "" : ", ") + p.name;
  throw std::invalid_argument("HandPose::named: unknown pose \"" + std::string(name) +
                              "\" (known: " + known + ")");
}

}  // namespace handpose::synth
