// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace handpose {

/// What a template shows.
enum class TemplateKind : std::uint8_t {
  gesture,      ///< a hand pose (palm, fist, gun, the approach poses, ...)
  object,       ///< an object alone (ball, bottle)
  interaction,  ///< a hand holding an object, as one cloud
};

[[nodiscard]] inline const char* kind_name(TemplateKind k) noexcept {
  switch (k) {
    case TemplateKind::object:
      return "object";
    case TemplateKind::interaction:
      return "interaction";
    case TemplateKind::gesture:
      break;
  }
  return "gesture";
}

/// A template: a cloud in the frame of the thing it shows (the hand's frame for gestures and
/// interactions, the object's for objects), and the pose it was seen at.
struct Template {
  std::string name;
  TemplateKind kind = TemplateKind::gesture;
  std::vector<Eigen::Vector3f> cloud;  ///< [m] model frame
  /// Where the template's view placed it: model frame -> camera frame.
  Eigen::Isometry3d T_camera_model = Eigen::Isometry3d::Identity();
  /// Interactions: the object held ("ball", "bottle") and its pose in the model (hand) frame,
  /// so a fitted interaction gives the object's pose too.
  std::string object;
  Eigen::Isometry3d T_model_object = Eigen::Isometry3d::Identity();
};

/// The templates a matcher chooses among: built in (synth::make_templates) or the user's own
/// clouds (scans of a real hand, say). Names are unique.
struct TemplateSet {
  std::vector<Template> templates;

  /// Adds a template.
  /// @throws std::invalid_argument for an empty name, a name already present, an empty cloud
  ///         or a non-finite point (nothing is added then)
  void add(Template t) {
    if (t.name.empty())
      throw std::invalid_argument("TemplateSet::add: a template needs a name");
    if (find(t.name) != nullptr)
      throw std::invalid_argument("TemplateSet::add: a template named \"" + t.name + "\" exists");
    if (t.cloud.empty())
      throw std::invalid_argument("TemplateSet::add: template \"" + t.name + "\" has no points");
    for (const auto& p : t.cloud) {
      if (!p.allFinite()) {
        throw std::invalid_argument("TemplateSet::add: template \"" + t.name +
                                    "\" has a non-finite point");
      }
    }
    templates.push_back(std::move(t));
  }
  [[nodiscard]] const Template* find(std::string_view name) const {
    for (const auto& t : templates) {
      if (t.name == name)
        return &t;
    }
    return nullptr;
  }
  /// @throws std::invalid_argument when there is no template of that name
  [[nodiscard]] const Template& at(std::string_view name) const {
    if (const Template* t = find(name))
      return *t;
    throw std::invalid_argument("TemplateSet::at: no template named \"" + std::string(name) + "\"");
  }
  [[nodiscard]] std::vector<const Template*> of_kind(TemplateKind k) const {
    std::vector<const Template*> out;
    for (const auto& t : templates) {
      if (t.kind == k)
        out.push_back(&t);
    }
    return out;
  }
  [[nodiscard]] std::size_t size() const noexcept { return templates.size(); }
};

/// The set mirrored across each model frame's y-z plane (x -> -x), names kept: a left hand's
/// templates from a right hand's. A mirrored template seen by the camera mirrored across its
/// own y-z plane is where the original was, so the poses stay rigid: T -> M T M, with
/// M = diag(-1, 1, 1).
[[nodiscard]] inline TemplateSet mirrored(const TemplateSet& set) {
  const Eigen::Matrix3d M = Eigen::Vector3d(-1.0, 1.0, 1.0).asDiagonal();
  const auto mirror = [&](const Eigen::Isometry3d& T) {
    Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
    out.linear() = M * T.linear() * M;
    out.translation() = M * T.translation();
    return out;
  };
  TemplateSet out;
  out.templates.reserve(set.templates.size());
  for (const Template& t : set.templates) {
    Template m = t;
    for (auto& p : m.cloud)
      p.x() = -p.x();
    m.T_camera_model = mirror(t.T_camera_model);
    m.T_model_object = mirror(t.T_model_object);
    out.templates.push_back(std::move(m));
  }
  return out;
}

}  // namespace handpose
