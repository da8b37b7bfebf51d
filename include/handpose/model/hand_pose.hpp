// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

// The 26-DoF hand's pose: its degrees of freedom, their limits, and the named poses (the
// gestures, grasps and counts the library knows).

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace handpose {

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

}  // namespace handpose
