// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// handpose.synth: the scripted sequences of the synthetic world, rendered to NumPy with their
// label images and truth.
#include <string>
#include <vector>

#include <handpose/synth/sequences.hpp>

#include "arrays.hpp"
#include "bindings.hpp"

namespace handpose::python {

namespace {

using synth::DepthFrame;
using synth::FrameTruth;
using synth::Sequence;

/// (H, W, ...) read-only view of a frame's per-pixel values.
template <class S>
py::array image_of(const void* data, const DepthFrame& f, py::ssize_t channels,
                   const py::handle& owner) {
  std::vector<py::ssize_t> shape{f.height, f.width};
  if (channels > 1)
    shape.push_back(channels);
  return read_only(py::array(py::dtype::of<S>(), shape, {}, data, owner));
}

void bind_types(py::module_& s) {
  py::class_<DepthFrame>(s, "Frame", "A rendered depth frame, organised, row-major.")
      .def_readonly("width", &DepthFrame::width)
      .def_readonly("height", &DepthFrame::height)
      .def_property_readonly(
          "points",
          [](py::object self) {
            const auto& f = self.cast<const DepthFrame&>();
            return image_of<float>(f.points.data(), f, 3, self);
          },
          "float32 (H, W, 3) [m], camera frame, read-only; NaN where nothing returns. "
          "HandPoseEstimator.process takes it as it is.")
      .def_property_readonly(
          "labels",
          [](py::object self) {
            const auto& f = self.cast<const DepthFrame&>();
            static_assert(sizeof(synth::Label) == 1);
            return image_of<std::uint8_t>(f.labels.data(), f, 1, self);
          },
          "uint8 (H, W): what each pixel sees, an index into synth.label_names "
          "(0 none, 1 wall, 2 table, 3 hand, 4 arm, 5 object).")
      .def("finite_count", &DepthFrame::finite_count);

  py::class_<FrameTruth>(s, "FrameTruth", "A frame's ground truth (camera frame, metres).")
      .def_readonly("gesture", &FrameTruth::gesture, "The hand's named pose.")
      .def_property_readonly("T_camera_hand",
                             [](const FrameTruth& t) { return matrix_of(t.T_camera_hand); })
      .def_readonly("object", &FrameTruth::object, "'ball', 'bottle' or ''.")
      .def_property_readonly("T_camera_object",
                             [](const FrameTruth& t) { return matrix_of(t.T_camera_object); })
      .def_readonly("touching", &FrameTruth::touching,
                    "The hand touches the object (the interaction template should win).")
      .def_property_readonly("handedness",
                             [](const FrameTruth& t) { return handedness_name(t.handedness); })
      .def_property_readonly(
          "keypoints",
          [](const FrameTruth& t) {
            const auto k = t.joints.keypoints();
            py::array_t<double> a({py::ssize_t{keypoint_count}, py::ssize_t{3}});
            for (std::size_t i = 0; i < k.size(); ++i)
              for (int c = 0; c < 3; ++c)
                a.mutable_at(static_cast<py::ssize_t>(i), c) = k[i][c];
            return a;
          },
          "float64 (21, 3) [m]: the hand's 21 keypoints in the common order.");

  py::class_<Sequence>(s, "Sequence", "A scripted sequence: its frames' scenes and truth.")
      .def_readonly("name", &Sequence::name)
      .def_readonly("seed", &Sequence::seed)
      .def("__len__", &Sequence::size)
      .def_property_readonly(
          "camera",
          [](const Sequence& q) {
            py::dict d;
            d["fx"] = q.camera.fx;
            d["fy"] = q.camera.fy;
            d["cx"] = q.camera.cx;
            d["cy"] = q.camera.cy;
            d["width"] = q.camera.width;
            d["height"] = q.camera.height;
            return d;
          },
          "dict: the camera's fx, fy, cx, cy [px], width, height: HandPoseEstimator.set_view.")
      .def(
          "render",
          [](const Sequence& q, std::size_t i) {
            py::gil_scoped_release free;
            return q.render(i);
          },
          py::arg("i"),
          "render(i) -> Frame: frame i's depth and label images; the same (sequence, i) gives "
          "the same frame. IndexError past the end.")
      .def(
          "truth",
          [](py::object self, std::size_t i) {
            const auto& q = self.cast<const Sequence&>();
            return py::cast(&q.frames.at(i).truth, py::return_value_policy::reference_internal,
                            self);
          },
          py::arg("i"), "truth(i) -> FrameTruth of frame i.")
      .def(
          "time", [](const Sequence& q, std::size_t i) { return q.frames.at(i).time; },
          py::arg("i"), "time(i) -> [s], at 30 Hz.");
}

}  // namespace

void bind_synth(py::module_& m) {
  py::module_ s =
      m.def_submodule("synth",
                      "The synthetic world: the 26-DoF hand and the objects before a simulated "
                      "Kinect v1, in scripted sequences with their truth.");
  bind_types(s);
  std::vector<std::string> labels;
  for (int l = 0; l <= static_cast<int>(synth::Label::object); ++l)
    labels.emplace_back(synth::label_name(static_cast<synth::Label>(l)));
  s.add_object("label_names", py::cast(labels));
  s.def("sequence_names", &synth::sequence_names, "The sequences make_sequence knows.");
  s.def("gesture_names", &synth::gesture_names,
        "Every named hand pose (the gesture templates TemplateSet.builtin renders).");

  const synth::SequenceParams sd{};
  s.def(
      "make_sequence",
      [](const std::string& name, std::uint64_t seed, double hand_distance, double noise_scale,
         int frames, double speed, double wall_distance, double hand_scale,
         const std::string& handedness) {
        synth::SequenceParams p;
        p.seed = seed;
        p.hand_distance = hand_distance;
        p.noise_scale = noise_scale;
        p.frames = frames;
        p.speed = speed;
        p.wall_distance = wall_distance;
        p.hand.scale = hand_scale;
        p.handedness = handedness_of(handedness);
        py::gil_scoped_release free;
        return synth::make_sequence(name, p);
      },
      py::arg("name"), py::arg("seed") = sd.seed, py::arg("hand_distance") = sd.hand_distance,
      py::arg("noise_scale") = sd.noise_scale, py::arg("frames") = sd.frames,
      py::arg("speed") = sd.speed, py::arg("wall_distance") = sd.wall_distance,
      py::arg("hand_scale") = sd.hand.scale, py::arg("handedness") = "right",
      "make_sequence(name, seed=0, hand_distance=1.8, noise_scale=1.0, frames=0, speed=1.0, "
      "wall_distance=2.0, hand_scale=1.0, handedness='right') -> Sequence: a scripted "
      "sequence (sequence_names()) of the hand hand_distance [m] from the camera before a "
      "wall at wall_distance [m]; noise_scale multiplies the sensor noise (0: none); frames: "
      "0 = its own length; speed > 1 plays the script faster; hand_scale: the hand's size.");
}

}  // namespace handpose::python
