// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// handpose.Template and handpose.TemplateSet: the library's rendered templates, or your own.
#include <algorithm>
#include <optional>
#include <string>
#include <vector>

#include <handpose/core/template_set.hpp>
#include <handpose/synth/templates.hpp>

#include "arrays.hpp"
#include "bindings.hpp"

namespace handpose::python {

namespace {

TemplateKind kind_of(const std::string& name) {
  if (name == "gesture")
    return TemplateKind::gesture;
  if (name == "object")
    return TemplateKind::object;
  if (name == "interaction")
    return TemplateKind::interaction;
  throw py::value_error("kind: 'gesture', 'object' or 'interaction', not '" + name + "'");
}

std::vector<Eigen::Vector3f> cloud_of(const py::handle& obj) {
  const Points p = points_of(obj, "cloud");
  std::vector<Eigen::Vector3f> out(p.size());
  visit(p, [&](const auto& v) {
    for (std::size_t i = 0; i < v.count; ++i)
      out[i] = point3d(v, i).template cast<float>();
  });
  return out;
}

}  // namespace

TemplateSet builtin_templates(const std::optional<std::vector<std::string>>& names,
                              const std::string& handedness, double distance, bool noisy,
                              std::uint64_t seed, std::size_t max_points, double hand_scale) {
  synth::TemplateParams tp;
  tp.distance = distance;
  tp.noisy = noisy;
  tp.seed = seed;
  tp.max_points = max_points;
  tp.hand.scale = hand_scale;
  tp.handedness = handedness_of(handedness);
  TemplateSet all;
  {
    py::gil_scoped_release free;
    all = synth::make_templates(tp);
  }
  if (!names)
    return all;
  TemplateSet some;
  for (const auto& n : *names)
    (void)all.at(n);  // an unknown name is an error, not an empty set
  for (const auto& t : all.templates)
    if (std::find(names->begin(), names->end(), t.name) != names->end())
      some.add(t);
  return some;
}

Handedness handedness_of(const std::string& name) {
  if (name == "right")
    return Handedness::right;
  if (name == "left")
    return Handedness::left;
  throw py::value_error("handedness: 'right' or 'left', not '" + name + "'");
}

void bind_templates(py::module_& m) {
  py::class_<Template>(m, "Template",
                       "A template: a cloud in the frame of what it shows (the hand's frame "
                       "for gestures and interactions, the object's for objects).")
      .def_readonly("name", &Template::name)
      .def_property_readonly(
          "kind", [](const Template& t) { return kind_name(t.kind); },
          "'gesture', 'object' or 'interaction'.")
      .def_property_readonly(
          "cloud",
          [](py::object self) {
            return rows_of<Eigen::Vector3f>(self.cast<const Template&>().cloud, self);
          },
          "float32 (N, 3) [m], model frame, read-only.")
      .def_property_readonly(
          "T_camera_model", [](const Template& t) { return matrix_of(t.T_camera_model); },
          "(4, 4): where the template's view placed it, model frame -> camera frame.")
      .def_readonly("object", &Template::object, "Interactions: the object held.")
      .def_property_readonly(
          "T_model_object", [](const Template& t) { return matrix_of(t.T_model_object); },
          "(4, 4): interactions: the object's pose in the model (hand) frame.")
      .def("__repr__", [](const Template& t) {
        return "Template('" + t.name + "', kind='" + kind_name(t.kind) +
               "', points=" + std::to_string(t.cloud.size()) + ")";
      });

  const synth::TemplateParams td{};
  py::class_<TemplateSet>(m, "TemplateSet",
                          "TemplateSet(): the templates a HandPoseEstimator chooses among, "
                          "empty; TemplateSet.builtin() for the library's. Names are unique.")
      .def(py::init<>())
      .def_static("builtin", &builtin_templates, py::arg("names") = py::none(),
                  py::arg("handedness") = "right", py::arg("distance") = td.distance,
                  py::arg("noisy") = td.noisy, py::arg("seed") = td.seed,
                  py::arg("max_points") = td.max_points, py::arg("hand_scale") = td.hand.scale,
                  "builtin(names=None, handedness='right', distance=1.8, noisy=False, seed=0, "
                  "max_points=0, hand_scale=1.0) -> TemplateSet: the library's templates "
                  "(every named gesture, 'ball', 'bottle', 'hand_ball', 'hand_bottle'; only "
                  "`names` when given) rendered of the 26-DoF hand (hand_scale times the "
                  "standard one, a left hand mirrored) `distance` [m] in front of a Kinect v1, "
                  "exact (or with its noise, seeded); max_points > 0 voxel-downsamples each.")
      .def(
          "add",
          [](TemplateSet& set, const std::string& name, const py::handle& cloud,
             const std::string& kind, const py::object& T_camera_model, const std::string& object,
             const py::object& T_model_object) {
            Template t;
            t.name = name;
            t.kind = kind_of(kind);
            t.cloud = cloud_of(cloud);
            t.T_camera_model = pose_of(T_camera_model, "T_camera_model");
            t.object = object;
            t.T_model_object = pose_of(T_model_object, "T_model_object");
            set.add(std::move(t));
          },
          py::arg("name"), py::arg("cloud"), py::arg("kind") = "gesture",
          py::arg("T_camera_model") = py::none(), py::arg("object") = "",
          py::arg("T_model_object") = py::none(),
          "add(name, cloud, kind='gesture', T_camera_model=None, object='', "
          "T_model_object=None): adds your own template (cloud (N, 3) [m], copied, in the "
          "model frame); ValueError for an empty or taken name, no points or a non-finite one "
          "(nothing is added then).")
      .def_property_readonly(
          "names",
          [](const TemplateSet& s) {
            std::vector<std::string> out;
            for (const auto& t : s.templates)
              out.push_back(t.name);
            return out;
          },
          "The templates' names, in order.")
      .def("__len__", &TemplateSet::size)
      .def(
          "__contains__",
          [](const TemplateSet& s, const std::string& name) { return s.find(name) != nullptr; },
          py::arg("name"))
      .def(
          "__getitem__",
          [](py::object self, const std::string& name) {
            const Template* t = self.cast<const TemplateSet&>().find(name);
            if (t == nullptr)
              throw py::key_error("no template named '" + name + "'");
            return py::cast(t, py::return_value_policy::reference_internal, self);
          },
          py::arg("name"))
      .def(
          "__iter__",
          [](const TemplateSet& s) {
            return py::make_iterator(s.templates.begin(), s.templates.end());
          },
          py::keep_alive<0, 1>())
      .def("__repr__", [](const TemplateSet& s) {
        std::string names;
        for (const auto& t : s.templates)
          names += (names.empty() ? "'" : ", '") + t.name + "'";
        return "TemplateSet([" + names + "])";
      });
}

}  // namespace handpose::python
