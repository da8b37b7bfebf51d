// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

// Gestures read from a fitted hand: what each finger does (extended, bent, curled) and where
// the thumb is (out, across the palm, touching a fingertip), matched against a table that
// names every gesture the library knows. A pose no named gesture fits is `other`.

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <handpose/model/hand_model.hpp>

namespace handpose {

/// What a finger does, from its total flexion (MCP + PIP + DIP).
enum class FingerState : int { extended, bent, curled };
/// Where the thumb is.
enum class ThumbState : int {
  out,       ///< swung out, its tip clear of the palm's radial edge (a gun's hammer, thumbs-up)
  across,    ///< against or over the palm or the curled fingers (a fist's, a pointing hand's)
  touching,  ///< its tip on the tip of a finger that is not curled (ok, pinch)
};

[[nodiscard]] inline const char* finger_state_name(FingerState s) noexcept {
  return s == FingerState::extended ? "extended" : s == FingerState::bent ? "bent" : "curled";
}
[[nodiscard]] inline const char* thumb_state_name(ThumbState s) noexcept {
  return s == ThumbState::out ? "out" : s == ThumbState::across ? "across" : "touching";
}

/// The states of a hand: index, middle, ring, little; the thumb.
struct FingerStates {
  std::array<FingerState, 4> fingers{};
  ThumbState thumb = ThumbState::across;
  /// The finger the thumb touches (0 index .. 3 little), -1 when it touches none.
  int touched = -1;
  friend bool operator==(const FingerStates&, const FingerStates&) = default;
};

/// Where the states' boundaries lie: fractions of the fist's total finger flexion and lengths
/// in units of the hand's own dimensions, so that they hold for every hand size.
struct FingerStateParams {
  /// A finger whose total flexion is below this share of a fully curled finger's (250 deg,
  /// the fist's) is extended; above `curled`, curled; between, bent.
  double extended = 0.25;
  double curled = 0.6;
  /// The thumb is out when its tip is clear of the hand (farther than `clear_radii` thumb radii
  /// from the palm's and every finger's surface), beyond the palm's radial edge, and not over
  /// the palm's face: over it is within `over_palm_diameters` thumb diameters of the radial
  /// edge and as many in front of the palm's face. A tip resting against the side of a curled
  /// index (a fist's) or held over the palm (a pointing hand's) is across.
  double clear_radii = 1.0;
  double over_palm_diameters = 1.0;
  /// The thumb touches a fingertip closer than this many times the two radii's sum.
  double touch_radii = 1.5;
};

namespace detail {

/// The distance from `p` to the nearest point of the palm (its box) or of a finger (the
/// axes of its three bones, less the finger's radius) [m]; `j` in the right hand's frame.
[[nodiscard]] inline double gap_to_hand(const HandModel& model, const HandJoints& j,
                                        const Eigen::Vector3d& p) {
  const HandDimensions& d = model.dimensions();
  const Eigen::Vector3d half =
      Eigen::Vector3d(d.palm_width, d.palm_length, d.palm_thickness) * (d.scale / 2);
  double gap = (p - p.cwiseMax(-half).cwiseMin(half)).norm();
  for (std::size_t f = 0; f < 4; ++f) {
    for (std::size_t b = 0; b < 3; ++b) {
      const Eigen::Vector3d a = j.fingers[f][b], ab = j.fingers[f][b + 1] - a;
      const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-18), 0.0, 1.0);
      gap = std::min(gap, (a + t * ab - p).norm() - d.finger_radius[f] * d.scale);
    }
  }
  return gap;
}

}  // namespace detail

/// The finger and thumb states of `pose` on `model` (its dimensions, either hand).
[[nodiscard]] inline FingerStates finger_states(const HandModel& model, const HandPose& pose,
                                                const FingerStateParams& p = {}) {
  constexpr double full_curl = 250.0 * std::numbers::pi / 180.0;
  const HandPose v = model.valid(pose);
  FingerStates s;
  for (int f = 0; f < 4; ++f) {
    const int b = static_cast<int>(Dof::index_mcp_flexion) + 4 * f;
    const double flex =
        v[static_cast<Dof>(b)] + v[static_cast<Dof>(b + 2)] + v[static_cast<Dof>(b + 3)];
    s.fingers[static_cast<std::size_t>(f)] = flex < p.extended * full_curl ? FingerState::extended
                                             : flex > p.curled * full_curl ? FingerState::curled
                                                                           : FingerState::bent;
  }
  // In the right hand's frame (a left hand's mirrored back), so that +x is the thumb's side.
  HandJoints j = model.joints(v);
  if (model.handedness() == Handedness::left)
    j = j.mirrored();
  const HandDimensions& d = model.dimensions();
  const Eigen::Vector3d tip = j.thumb[3];
  double nearest = 1e300;
  for (int f = 0; f < 4; ++f) {
    const auto fi = static_cast<std::size_t>(f);
    if (s.fingers[fi] == FingerState::curled)
      continue;
    const double gap = (j.fingers[fi][3] - tip).norm();
    const double touch = p.touch_radii * (d.thumb_radius + d.finger_radius[fi]) * d.scale;
    if (gap < touch && gap < nearest) {
      nearest = gap;
      s.touched = f;
    }
  }
  const double thumb_r = d.thumb_radius * d.scale;
  const double edge = d.palm_width * d.scale / 2;
  const double margin = p.over_palm_diameters * 2.0 * thumb_r;
  const bool over_palm =
      tip.x() < edge + margin && tip.z() > d.palm_thickness * d.scale / 2 + margin;
  const bool clear = detail::gap_to_hand(model, j, tip) > (p.clear_radii + 1.0) * thumb_r;
  if (s.touched >= 0)
    s.thumb = ThumbState::touching;
  else if (clear && tip.x() > edge && !over_palm)
    s.thumb = ThumbState::out;
  else
    s.thumb = ThumbState::across;
  return s;
}

/// One named gesture as finger states: per finger the states it allows, and the thumb's.
struct GestureRule {
  const char* name;
  std::array<std::array<bool, 3>, 4> fingers;  ///< [finger][FingerState] allowed
  std::array<bool, 3> thumb;                   ///< [ThumbState] allowed
  [[nodiscard]] bool matches(const FingerStates& s) const {
    for (std::size_t f = 0; f < 4; ++f) {
      if (!fingers[f][static_cast<std::size_t>(s.fingers[f])])
        return false;
    }
    return thumb[static_cast<std::size_t>(s.thumb)];
  }
};

/// The gestures the library knows, most specific first (the first match wins): every named
/// pose that is a gesture. Palm is the four fingers extended whether spread or together, the
/// thumb anywhere; count_4 the same with the thumb across, so it comes first.
[[nodiscard]] inline const std::vector<GestureRule>& gesture_rules() {
  constexpr std::array<bool, 3> E{true, false, false}, C{false, false, true}, BC{false, true, true};
  constexpr std::array<bool, 3> out{true, false, false}, across{false, true, false},
      touch{false, false, true}, any{true, true, true};
  static const std::vector<GestureRule> rules{
      {"fist", {C, C, C, C}, across},     {"thumbs_up", {C, C, C, C}, out},
      {"pointing", {E, C, C, C}, across}, {"gun", {E, C, C, C}, out},
      {"victory", {E, E, C, C}, across},  {"count_3", {E, E, E, C}, across},
      {"ok", {BC, E, E, E}, touch},       {"pinch", {BC, C, C, C}, touch},
      {"count_4", {E, E, E, E}, across},  {"palm", {E, E, E, E}, any},
  };
  return rules;
}

/// Whether `name` is a gesture of the table (gesture_rules()).
[[nodiscard]] inline bool has_gesture_rule(std::string_view name) {
  const auto& rules = gesture_rules();
  return std::any_of(rules.begin(), rules.end(),
                     [&](const GestureRule& r) { return name == r.name; });
}

/// The name of the first rule that matches `s` among `names` (every known gesture when
/// empty), or "other".
[[nodiscard]] inline std::string gesture_of(const FingerStates& s,
                                            std::span<const std::string> names = {}) {
  for (const GestureRule& r : gesture_rules()) {
    const bool active =
        names.empty() || std::find(names.begin(), names.end(), r.name) != names.end();
    if (active && r.matches(s))
      return r.name;
  }
  return "other";
}

}  // namespace handpose
