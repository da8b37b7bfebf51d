// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>
#include <limits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <handpose/core/random.hpp>
#include <handpose/synth/camera.hpp>
#include <handpose/synth/hand.hpp>
#include <handpose/synth/objects.hpp>
#include <handpose/synth/templates.hpp>

namespace handpose::synth {

/// Parameters of make_sequence().
struct SequenceParams {
  std::uint64_t seed = 0;      ///< the sensor noise of every frame derives from it
  double hand_distance = 1.8;  ///< [m] the hand's (and the object's) distance from the camera
  double noise_scale = 1.0;    ///< multiplies the sensor noise (0 = noise-free depth)
  int frames = 0;              ///< 0 = the sequence's own length (divided by `speed`)
  double speed = 1.0;          ///< > 1 moves faster: the same script in fewer frames
  double wall_distance = 2.0;  ///< [m] pushed back to hand_distance + 0.2 when closer
  DepthCamera camera{};        ///< its sensor model, with noise_scale applied
  HandDimensions hand{};
  Handedness handedness = Handedness::right;  ///< a left hand is the mirrored model
  ObjectDimensions objects{};

  void validate() const {
    camera.validate();
    hand.validate();
    objects.validate();
    if (!(hand_distance >= camera.min_range + 0.1 && hand_distance <= camera.max_range - 0.3))
      throw std::invalid_argument(
          "SequenceParams: hand_distance must lie within the camera's range");
    if (!(noise_scale >= 0.0) || !std::isfinite(noise_scale))
      throw std::invalid_argument("SequenceParams: noise_scale must be >= 0 and finite");
    if (frames < 0)
      throw std::invalid_argument("SequenceParams: frames must be >= 0");
    if (!(speed > 0.0) || !std::isfinite(speed))
      throw std::invalid_argument("SequenceParams: speed must be > 0 and finite");
    if (!(wall_distance > 0.0) || !std::isfinite(wall_distance))
      throw std::invalid_argument("SequenceParams: wall_distance must be > 0 and finite");
  }
};

/// The ground truth of one frame (camera frame, metres).
struct FrameTruth {
  std::string gesture;  ///< the hand's named pose (the template that should win)
  Eigen::Isometry3d T_camera_hand = Eigen::Isometry3d::Identity();
  std::string object;  ///< "ball", "bottle", or empty
  Eigen::Isometry3d T_camera_object = Eigen::Isometry3d::Identity();
  /// The hand's surface within 1 cm of the object's (they form one cluster): the interaction
  /// template should win.
  bool touching = false;
  HandJoints joints;  ///< the hand's joints in the camera frame
  Handedness handedness = Handedness::right;
};

struct SequenceFrame {
  int index = 0;
  double time = 0.0;  ///< [s] at 30 Hz
  Scene scene;        ///< camera frame
  FrameTruth truth;
};

/// A scripted sequence: the scenes and their truth; render(i) makes frame i's depth image
/// (with its label image as the ground-truth segmentation).
struct Sequence {
  std::string name;
  DepthCamera camera;
  std::uint64_t seed = 0;
  std::vector<SequenceFrame> frames;

  [[nodiscard]] std::size_t size() const noexcept { return frames.size(); }
  /// Frame i rendered; the same (sequence, i) gives the same frame.
  /// @throws std::out_of_range for i >= size()
  [[nodiscard]] DepthFrame render(std::size_t i) const {
    return camera.render(frames.at(i).scene, splitmix64(seed + i));
  }
};

/// A scene of the kind the paper's experiments show, in the camera frame.
struct SceneSpec {
  double wall_distance = 2.0;  ///< [m] a wall facing the camera; <= 0: none
  /// A table top `table_height` below the optical axis (camera y points down), reaching from
  /// `table_near` to the wall, 1.2 m wide.
  bool table = false;
  double table_height = 0.25;
  double table_near = 1.35;
  bool hand = true;
  HandPose pose = HandPose::named("palm");
  Eigen::Isometry3d T_camera_hand = canonical_view(1.8);
  bool forearm = true;
  std::string object;  ///< "", "ball" or "bottle"
  Eigen::Isometry3d T_camera_object = Eigen::Isometry3d::Identity();
};

/// The primitives of `spec` (the hand shaped by `model`, the objects by `objects`).
/// @throws std::invalid_argument for an unknown object or a table without a wall beyond it
[[nodiscard]] inline Scene make_scene(const SceneSpec& spec, const HandModel& model = HandModel{},
                                      const ObjectDimensions& objects = {}) {
  Scene s;
  if (!spec.object.empty()) {
    if (spec.object != "ball" && spec.object != "bottle")
      throw std::invalid_argument("make_scene: object must be \"\", \"ball\" or \"bottle\"");
    s.add((spec.object == "ball" ? make_ball(objects) : make_bottle(objects))
              .transformed(spec.T_camera_object));
  }
  if (spec.hand)
    s.add(hand_primitives(model, spec.pose, spec.forearm).transformed(spec.T_camera_hand));
  const double wall = spec.wall_distance;
  if (wall > 0.0)
    s.add(Primitive::plane({0.0, 0.0, wall}, {0.0, 0.0, -1.0}, Label::wall));
  if (spec.table) {
    if (!(wall > spec.table_near))
      throw std::invalid_argument("make_scene: a table needs a wall beyond table_near");
    s.add(Primitive::plane({0.0, spec.table_height, (spec.table_near + wall) / 2}, {0.0, -1.0, 0.0},
                           Label::table, Eigen::Vector3d::UnitX(), 0.6,
                           (wall - spec.table_near) / 2));
  }
  return s;
}

namespace detail {

/// Distance between segments [a0, a1] and [b0, b1].
inline double segment_distance(const Eigen::Vector3d& a0, const Eigen::Vector3d& a1,
                               const Eigen::Vector3d& b0, const Eigen::Vector3d& b1) {
  // Sampled finely along one segment, exact to the other: ample for contact at the mm level.
  const Eigen::Vector3d ab = b1 - b0;
  const double len2 = ab.squaredNorm();
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= 64; ++i) {
    const Eigen::Vector3d p = a0 + (a1 - a0) * (i / 64.0);
    const double s = len2 > 0.0 ? std::clamp((p - b0).dot(ab) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, (p - b0 - s * ab).norm());
  }
  return best;
}

/// A primitive as a swept sphere (segment and radius) for contact tests: exact for spheres,
/// capsules and cylinders, the inscribed long axis for boxes and ellipsoids.
inline std::tuple<Eigen::Vector3d, Eigen::Vector3d, double> swept(const Primitive& p) {
  using S = Primitive::Shape;
  if (p.shape() == S::sphere)
    return {p.a(), p.a(), p.radius()};
  if (p.shape() == S::capsule || p.shape() == S::cylinder)
    return {p.a(), p.b(), p.radius()};
  Eigen::Index k = 0;
  p.half().maxCoeff(&k);
  Eigen::Vector3d h = p.half();
  const Eigen::Vector3d axis = p.axes().col(k) * (h[k] - std::min({h.x(), h.y(), h.z()}));
  h[k] = std::numeric_limits<double>::infinity();
  return {p.a() - axis, p.a() + axis, h.minCoeff()};
}

/// The gap between the surfaces of two sets of primitives (<= 0 where they overlap).
inline double contact_gap(const Scene& a, const Scene& b) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& pa : a.primitives) {
    if (!pa.bounded() || pa.shape() == Primitive::Shape::plane)
      continue;
    const auto [a0, a1, ra] = swept(pa);
    for (const auto& pb : b.primitives) {
      if (!pb.bounded() || pb.shape() == Primitive::Shape::plane)
        continue;
      const auto [b0, b1, rb] = swept(pb);
      best = std::min(best, segment_distance(a0, a1, b0, b1) - ra - rb);
    }
  }
  return best;
}

}  // namespace detail

/// The names make_sequence() knows.
[[nodiscard]] inline const std::vector<std::string>& sequence_names() {
  static const std::vector<std::string> n{"static", "rotate", "ball", "bottle", "gestures"};
  return n;
}

namespace detail {

inline constexpr double frame_rate = 30.0;

inline Eigen::Matrix3d axis_rotation(const Eigen::Vector3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

/// A triangle wave 0 -> 1 -> -1 -> 0 over s in [0, 1].
inline double sweep(double s) {
  s = s - std::floor(s);
  if (s < 0.25)
    return 4.0 * s;
  if (s < 0.75)
    return 2.0 - 4.0 * s;
  return 4.0 * s - 4.0;
}

/// Throws for a name sequence_names() does not list, naming those it does.
inline void check_sequence_name(const std::string& n) {
  if (std::find(sequence_names().begin(), sequence_names().end(), n) != sequence_names().end())
    return;
  std::string known;
  for (const auto& s : sequence_names())
    known += (known.empty() ? "" : ", ") + s;
  throw std::invalid_argument("make_sequence: unknown sequence \"" + n + "\" (known: " + known +
                              ")");
}

/// The small motions of a held gesture: a slow wobble of the hand about its centre at script
/// time t [s].
[[nodiscard]] inline Eigen::Isometry3d wobble(double t, double phase) {
  constexpr double deg = std::numbers::pi / 180.0;
  Eigen::Isometry3d W = Eigen::Isometry3d::Identity();
  W.linear() = axis_rotation(Eigen::Vector3d::UnitY(), 6 * deg * std::sin(1.9 * t + phase)) *
               axis_rotation(Eigen::Vector3d::UnitZ(), 4 * deg * std::sin(1.3 * t + phase));
  W.translation() = Eigen::Vector3d(0.010 * std::sin(1.7 * t + phase), 0.008 * std::sin(1.1 * t),
                                    0.006 * std::sin(0.9 * t + phase));
  return W;
}

/// "static" and "gestures" at script phase s in [0, 1) and time t: the gesture (into truth)
/// and the hand's pose, seen from its template's view at distance d.
[[nodiscard]] inline Eigen::Isometry3d gesture_script(const std::string& n, double s, double t,
                                                      double d, FrameTruth& truth) {
  const auto& names =
      n == "static" ? std::vector<std::string>{"palm", "gun", "fist"} : HandPose::names();
  const auto k = std::min(names.size() - 1, static_cast<std::size_t>(s * names.size()));
  truth.gesture = names[k];
  Eigen::Isometry3d T_hand = template_view(truth.gesture, d);
  if (k > 0) {
    // A gesture seen from another view than the one before turns into it over the first 40%
    // of its time (a hand turns; it does not jump).
    const Eigen::Quaterniond from(template_view(names[k - 1], d).linear());
    const Eigen::Quaterniond to(T_hand.linear());
    const double u = std::clamp(
        (s * static_cast<double>(names.size()) - static_cast<double>(k)) / 0.4, 0.0, 1.0);
    T_hand.linear() = from.slerp(u, to).toRotationMatrix();
  }
  const Eigen::Isometry3d W = wobble(t, static_cast<double>(k));
  T_hand.linear() = W.linear() * T_hand.linear();
  T_hand.translation() += W.translation();
  return T_hand;
}

/// "rotate" at phase s: the palm turning about the vertical axis to +-75 deg, then about the
/// viewing axis, from the canonical view at distance d.
[[nodiscard]] inline Eigen::Isometry3d rotate_script(double s, double d, FrameTruth& truth) {
  constexpr double deg = std::numbers::pi / 180.0;
  truth.gesture = "palm";
  const bool first = s < 0.5;
  const double a = 75 * deg * sweep(first ? 2 * s : 2 * s - 1);
  const Eigen::Vector3d axis = first ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitZ();
  Eigen::Isometry3d T_hand = canonical_view(d);
  T_hand.linear() = axis_rotation(axis, a) * T_hand.linear();
  return T_hand;
}

/// The grasping scripts' fixed poses: the object in the hand's grasp, and at rest on the table.
struct GraspScript {
  bool ball = true;
  Eigen::Isometry3d T_hand_object = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_rest = Eigen::Isometry3d::Identity();  ///< camera <- object, on the table
};

/// The ball rests on the table; the bottle lies on it (its axis horizontal), at distance d.
[[nodiscard]] inline GraspScript grasp_script(const HandModel& model, bool ball,
                                              const SequenceParams& p, double d, double table_y) {
  GraspScript g;
  g.ball = ball;
  g.T_hand_object = grasp_placement(
      model.joints(HandPose::named(ball ? "grasp_ball" : "grasp_bottle")), ball, p.objects, p.hand);
  const double lift = ball ? p.objects.ball_radius : p.objects.bottle_radius;
  g.T_rest.linear() = grasp_orientation() * g.T_hand_object.linear();
  g.T_rest.translation() = Eigen::Vector3d(-0.05, table_y - lift, d);
  return g;
}

/// "ball" and "bottle" at phase s: approach_1 [0, .25), approach_2 [.25, .45), approach_3
/// [.45, .6), grasp [.6, .75), lift [.75, 1). The hand closes in along +x from 25 cm to
/// contact; the object (into truth) moves with the hand once grasped.
[[nodiscard]] inline Eigen::Isometry3d grasp_phase(const GraspScript& g, const std::string& n,
                                                   double s, FrameTruth& truth) {
  const Eigen::Isometry3d T_grasp_hand = g.T_rest * g.T_hand_object.inverse();
  Eigen::Isometry3d T_object = g.T_rest;
  double gap = 0.0;
  bool holding = false;
  const auto lerp = [](double a, double b, double u) {
    return a + (b - a) * std::clamp(u, 0.0, 1.0);
  };
  if (s < 0.25) {
    truth.gesture = "approach_1";
    gap = lerp(0.25, 0.15, s / 0.25);
  } else if (s < 0.45) {
    truth.gesture = "approach_2";
    gap = lerp(0.15, 0.08, (s - 0.25) / 0.2);
  } else if (s < 0.6) {
    truth.gesture = "approach_3";
    gap = lerp(0.08, 0.04, (s - 0.45) / 0.15);
  } else {
    truth.gesture = g.ball ? "grasp_ball" : "grasp_bottle";
    holding = true;
    if (s >= 0.75)
      T_object.translation().y() -= lerp(0.0, 0.15, (s - 0.75) / 0.25);
  }
  Eigen::Isometry3d T_hand =
      holding ? Eigen::Isometry3d(T_object * g.T_hand_object.inverse()) : T_grasp_hand;
  T_hand.translation().x() += gap;
  T_hand.translation().y() -= gap * 0.3;
  truth.object = n;
  truth.T_camera_object = T_object;
  return T_hand;
}

}  // namespace detail

/// A named sequence at 30 Hz (see sequence_names()):
/// - "static": palm, gun and fist in turn, 2 s each, with small motions (+-1 cm, +-6 deg): the
///   paper's first experiment. 180 frames.
/// - "rotate": the palm turning about the vertical axis to +-75 deg, then about the viewing
///   axis to +-75 deg: the paper's second. 180 frames.
/// - "ball", "bottle": the object on a table; the hand reaches in from the right through
///   approach_1, approach_2, approach_3, grasps (grasp_ball / grasp_bottle, touching) and
///   lifts the object 15 cm. 150 frames.
/// - "gestures": every named pose in turn, 20 frames each, with small motions, each seen from
///   its template's view (template_view), turning into it over its first 8 frames.
/// The scene: a wall at wall_distance (facing the camera), a table for the grasping
/// sequences (its top 25 cm below the optical axis), the hand with its forearm.
/// @throws std::invalid_argument for an unknown name or bad parameters
[[nodiscard]] inline Sequence make_sequence(std::string_view name, const SequenceParams& p = {}) {
  p.validate();
  const std::string n(name);
  detail::check_sequence_name(n);
  const HandModel model(p.hand, JointLimits::standard(), p.handedness);
  Sequence seq;
  seq.name = n;
  seq.seed = p.seed;
  seq.camera = p.camera;
  seq.camera.sensor.noise_scale *= p.noise_scale;
  const double d = p.hand_distance;
  const bool grasping = n == "ball" || n == "bottle";
  const double table_y = 0.25;  // [m] the table's top below the optical axis
  int default_frames = 180;
  if (grasping)
    default_frames = 150;
  if (n == "gestures")
    default_frames = 20 * static_cast<int>(HandPose::names().size());
  const int frames = p.frames > 0
                         ? p.frames
                         : std::max(1, static_cast<int>(std::lround(default_frames / p.speed)));
  const double duration = default_frames / detail::frame_rate;  // [s] of script time
  constexpr double deg = std::numbers::pi / 180.0;
  const detail::GraspScript grasp =
      grasping ? detail::grasp_script(model, n == "ball", p, d, table_y) : detail::GraspScript{};
  SceneSpec spec;
  spec.wall_distance = std::max(p.wall_distance, d + 0.2);
  spec.table = grasping;
  spec.table_height = table_y;
  spec.table_near = d - 0.45;
  seq.frames.reserve(static_cast<std::size_t>(frames));
  for (int i = 0; i < frames; ++i) {
    const double s = frames > 1 ? static_cast<double>(i) / frames : 0.0;  // script phase [0, 1)
    SequenceFrame f;
    f.index = i;
    f.time = i / detail::frame_rate;
    FrameTruth& truth = f.truth;
    const Eigen::Isometry3d T_hand = n == "static" || n == "gestures"
                                         ? detail::gesture_script(n, s, s * duration, d, truth)
                                     : n == "rotate" ? detail::rotate_script(s, d, truth)
                                                     : detail::grasp_phase(grasp, n, s, truth);
    truth.T_camera_hand = T_hand;
    HandPose pose = HandPose::named(truth.gesture);
    // Reaching from the right, the wrist is extended so the forearm comes from the right and
    // from the camera's side (the wrist moves only the forearm: the hand's shape is the pose's).
    if (grasping)
      pose[Dof::wrist_flexion] = -60 * deg;
    truth.joints = model.joints(pose).transformed(T_hand);
    truth.handedness = p.handedness;
    if (grasping) {
      // Touching: the hand's surface within 1 cm of the object's (where their clusters merge).
      const Scene hand = hand_primitives(model, pose, false).transformed(T_hand);
      const Scene object = (grasp.ball ? make_ball(p.objects) : make_bottle(p.objects))
                               .transformed(truth.T_camera_object);
      truth.touching = detail::contact_gap(hand, object) < 0.01;
    }
    spec.pose = pose;
    spec.T_camera_hand = T_hand;
    spec.object = truth.object;
    spec.T_camera_object = truth.T_camera_object;
    f.scene = make_scene(spec, model, p.objects);
    seq.frames.push_back(std::move(f));
  }
  return seq;
}

}  // namespace handpose::synth
