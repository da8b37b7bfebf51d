// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <numbers>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <handpose/cloud/voxel.hpp>
#include <handpose/core/random.hpp>
#include <handpose/core/template_set.hpp>
#include <handpose/synth/camera.hpp>
#include <handpose/synth/hand.hpp>
#include <handpose/synth/objects.hpp>

namespace handpose::synth {

/// How make_templates() renders.
struct TemplateParams {
  /// The camera; its sensor model is used only when `noisy` is set.
  DepthCamera camera{};
  bool noisy = false;  ///< render with the sensor model (default: the exact surface)
  std::uint64_t seed = 0;
  double distance = 1.8;       ///< [m] the hand (or object) in front of the camera
  std::size_t max_points = 0;  ///< > 0: voxel-downsample each cloud to at most this many
  HandDimensions hand{};
  /// The hand the gestures and interactions are rendered of (a left one: the mirrored model,
  /// seen from the same views): PoseMatcher::set_left_templates.
  Handedness handedness = Handedness::right;
  ObjectDimensions objects{};

  void validate() const {
    camera.validate();
    if (!(distance > camera.min_range) || !(distance < camera.max_range) ||
        !std::isfinite(distance))
      throw std::invalid_argument("TemplateParams: distance must lie within the camera's range");
    hand.validate();
    objects.validate();
  }
};

/// The gestures make_templates() renders (every named pose).
[[nodiscard]] inline const std::vector<std::string>& gesture_names() {
  return HandPose::names();
}

/// Where the bottle stands relative to the canonical view: upright (its +y up, -y of the
/// camera), its z towards the camera. The ball's rotation is irrelevant.
[[nodiscard]] inline Eigen::Isometry3d upright_view(double distance) {
  return canonical_view(distance);  // diag(1, -1, -1): y up, z towards the camera
}

/// The hand posed for grasping `object` ("ball" or "bottle") together with the object, in the
/// hand frame, and T_hand_object.
[[nodiscard]] inline std::pair<Scene, Eigen::Isometry3d> interaction_scene(
    const std::string& object, const HandModel& model = HandModel{},
    const ObjectDimensions& d = {}) {
  const bool ball = object == "ball";
  if (!ball && object != "bottle")
    throw std::invalid_argument("interaction_scene: object must be \"ball\" or \"bottle\"");
  const HandPose pose = HandPose::named(ball ? "grasp_ball" : "grasp_bottle");
  const Eigen::Isometry3d T_hand_object =
      grasp_placement(model.joints(pose), ball, d, model.dimensions());
  Scene s = hand_primitives(model, pose, false);
  s.add((ball ? make_ball(d) : make_bottle(d)).transformed(T_hand_object));
  return {s, T_hand_object};
}

/// The hand's orientation in the camera frame while it reaches for and grasps an object, as
/// the grasping sequences show it and the approach, grasp and interaction templates are seen:
/// the hand to the right of the object with the fingers up and the palm facing it (-x),
/// turned 45 degrees about the vertical so that the camera sees the back of the hand too.
/// Columns: the hand's x, y, z in the camera frame.
[[nodiscard]] inline Eigen::Matrix3d grasp_orientation() {
  const double c = std::cos(std::numbers::pi / 4), s = std::sin(std::numbers::pi / 4);
  Eigen::Matrix3d R;
  R.col(1) = -Eigen::Vector3d::UnitY();    // fingers up
  R.col(2) = Eigen::Vector3d(-c, 0.0, s);  // palm: left and away from the camera
  R.col(0) = R.col(1).cross(R.col(2));     // thumb: horizontal
  return R;
}

/// Whether a named pose belongs to the grasping script (its template is seen from the grasp
/// view): the approach and grasp poses.
[[nodiscard]] inline bool grasp_pose(std::string_view name) {
  return name.starts_with("approach_") || name.starts_with("grasp_");
}

/// The view a gesture's template is rendered from, and in which the `gestures` sequence shows
/// it: the canonical view (palm facing the camera), or the grasp view for grasp_pose()s.
[[nodiscard]] inline Eigen::Isometry3d template_view(std::string_view name, double distance) {
  Eigen::Isometry3d T = canonical_view(distance);
  if (grasp_pose(name))
    T.linear() = grasp_orientation();
  return T;
}

namespace detail {

/// Renders `scene` (model frame) seen at T_camera_model and returns the points in the model
/// frame.
inline std::vector<Eigen::Vector3f> render_model(const Scene& scene, const Eigen::Isometry3d& T,
                                                 const TemplateParams& p, std::uint64_t seed) {
  const DepthCamera cam = p.noisy ? p.camera : p.camera.ideal();
  const DepthFrame f = cam.render(scene.transformed(T), seed);
  const Eigen::Isometry3f Tinv = T.inverse().cast<float>();
  std::vector<Eigen::Vector3f> pts;
  for (std::size_t i = 0; i < f.points.size(); ++i) {
    if (f.labels[i] != Label::none)
      pts.push_back(Tinv * f.points[i]);
  }
  if (p.max_points > 0)
    pts = voxel_downsample_to(pts, p.max_points);
  return pts;
}

}  // namespace detail

/// Every named gesture, the ball and the bottle, and the two interactions (hand + ball, hand
/// + bottle), rendered from the paper's canonical viewpoint: the hand `distance` in front of
/// the camera, palm facing it, fingers up (objects upright at the same distance). Gestures are
/// the hand without the forearm, in the hand frame (HandModel); objects in their own frames;
/// interactions in the hand frame. Names: the pose names, "ball", "bottle", "hand_ball",
/// "hand_bottle".
[[nodiscard]] inline TemplateSet make_templates(const TemplateParams& p = {}) {
  p.validate();
  const HandModel model(p.hand, JointLimits::standard(), p.handedness);
  TemplateSet set;
  std::uint64_t k = 0;
  const auto seed = [&] { return splitmix64(p.seed + k++); };
  const auto add = [&](std::string name, TemplateKind kind, const Scene& scene,
                       const Eigen::Isometry3d& T, std::string object = {},
                       const Eigen::Isometry3d& T_model_object = Eigen::Isometry3d::Identity()) {
    Template t;
    t.name = std::move(name);
    t.kind = kind;
    t.cloud = detail::render_model(scene, T, p, seed());
    t.T_camera_model = T;
    t.object = std::move(object);
    t.T_model_object = T_model_object;
    set.add(std::move(t));
  };
  for (const auto& name : gesture_names()) {
    const Scene s = hand_primitives(model, HandPose::named(name), false);
    const Eigen::Isometry3d T = template_view(name, p.distance);
    add(name, TemplateKind::gesture, s, T);
  }
  const Eigen::Isometry3d T_obj = upright_view(p.distance);
  add("ball", TemplateKind::object, make_ball(p.objects), T_obj);
  // The bottle as the grasping sequence shows it: lying on the table, its axis along the
  // grasping hand's knuckle line.
  Eigen::Isometry3d T_bottle = T_obj;
  T_bottle.linear() =
      grasp_orientation() *
      grasp_placement(model.joints(HandPose::named("grasp_bottle")), false, p.objects, p.hand)
          .linear();
  add("bottle", TemplateKind::object, make_bottle(p.objects), T_bottle);
  for (const std::string object : {"ball", "bottle"}) {
    const auto [scene, T_hand_object] = interaction_scene(object, model, p.objects);
    // The object's centre `distance` in front of the camera, the hand as when grasping.
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = grasp_orientation();
    T.translation() =
        Eigen::Vector3d(0.0, 0.0, p.distance) - T.linear() * T_hand_object.translation();
    add("hand_" + object, TemplateKind::interaction, scene, T, object, T_hand_object);
  }
  return set;
}

}  // namespace handpose::synth
