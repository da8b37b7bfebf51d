// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// handpose.HandPoseEstimator and what a frame reports: FrameResult, Track, Candidate,
// FittedHand, HandFit.
#include <chrono>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <handpose/matching.hpp>

#include "arrays.hpp"
#include "bindings.hpp"

namespace handpose::python {

namespace {

/// The elements of a result's vector as Python objects that refer into it (kept alive by it).
template <class T>
py::list items_of(const std::vector<T>& items, const py::handle& owner) {
  py::list out;
  for (const auto& item : items)
    out.append(py::cast(&item, py::return_value_policy::reference_internal, owner));
  return out;
}

py::dict finger_dict(const FingerStates& s) {
  static constexpr const char* names[] = {"index", "middle", "ring", "little"};
  py::dict d;
  for (std::size_t f = 0; f < 4; ++f)
    d[names[f]] = finger_state_name(s.fingers[f]);
  d["thumb"] = thumb_state_name(s.thumb);
  d["touched"] = s.touched >= 0 ? py::object(py::str(names[s.touched])) : py::object(py::none());
  return d;
}

py::dict residual_dict(const HandFitResiduals& r) {
  py::dict d;
  d["data_rms"] = r.data_rms;
  d["model_rms"] = r.model_rms;
  d["inlier_share"] = r.inlier_share;
  d["coverage"] = r.coverage;
  d["arm_coverage"] = r.arm_coverage;
  d["temporal"] = r.temporal;
  d["prior"] = r.prior;
  d["data_points"] = r.data_points;
  d["model_samples"] = r.model_samples;
  return d;
}

void bind_results(py::module_& m) {
  py::class_<Candidate>(m, "Candidate", "One candidate template's fit in a frame.")
      .def_readonly("template", &Candidate::template_name)
      .def_readonly("rmse", &Candidate::rmse, "[m] template -> data (the paper's).")
      .def_readonly("score", &Candidate::score, "[m] what decides among the candidates.")
      .def_readonly("probability", &Candidate::probability,
                    "(1 / score) / sum(1 / scores), the paper's form.")
      .def_readonly("fitness", &Candidate::fitness,
                    "Share of the template's points with a correspondence.")
      .def_property_readonly("T_camera_model",
                             [](const Candidate& c) { return matrix_of(c.T_camera_model); })
      .def("__repr__", [](const Candidate& c) {
        return "Candidate('" + c.template_name + "', rmse=" + std::to_string(c.rmse) +
               ", probability=" + std::to_string(c.probability) + ")";
      });

  py::class_<HandFit>(m, "HandFit", "The articulated fit of the 26-DoF hand model.")
      .def_property_readonly("status", [](const HandFit& f) { return status_of(f.status); })
      .def_property_readonly(
          "angles",
          [](const HandFit& f) {
            py::array_t<double> a(static_cast<py::ssize_t>(f.pose.angles.size()));
            std::copy(f.pose.angles.begin(), f.pose.angles.end(), a.mutable_data());
            return a;
          },
          "float64 (26,) [rad]: the joint angles in the model's DoF order (dof_names).")
      .def_property_readonly(
          "T_camera_hand", [](const HandFit& f) { return matrix_of(f.T_camera_hand); },
          "(4, 4): the hand frame's rigid pose in the camera frame (unscaled).")
      .def_readonly("scale", &HandFit::scale, "The model's global scale (1 = standard hand).")
      .def_property_readonly("handedness",
                             [](const HandFit& f) { return handedness_name(f.handedness); })
      .def_property_readonly(
          "residuals", [](const HandFit& f) { return residual_dict(f.residuals); },
          "dict: data_rms, model_rms [m], inlier_share, coverage, arm_coverage, temporal, "
          "prior, data_points, model_samples.")
      .def_readonly("energy", &HandFit::energy, "[m^2] the data terms'.")
      .def_readonly("iterations", &HandFit::iterations)
      .def_property_readonly(
          "keypoints",
          [](py::object self) {
            const auto& k = self.cast<const HandFit&>().keypoints;
            return rows_of<Eigen::Vector3d>(k, self);
          },
          "float64 (21, 3) [m], camera frame: wrist; thumb CMC, MCP, IP, tip; index, middle, "
          "ring, little: MCP, PIP, DIP, tip.");

  py::class_<FittedHand>(m, "FittedHand", "The hand track's fitted hand.")
      .def_readonly("gesture", &FittedHand::gesture,
                    "What the finger states read as (after the hysteresis); 'other' when no "
                    "gesture of the estimator's fits.")
      .def_property_readonly(
          "fingers", [](const FittedHand& h) { return finger_dict(h.fingers); },
          "dict: index, middle, ring, little: 'extended', 'bent' or 'curled'; thumb; touched: "
          "the finger the thumb touches or None.")
      .def_property_readonly(
          "fit",
          [](py::object self) {
            return py::cast(&self.cast<const FittedHand&>().fit,
                            py::return_value_policy::reference_internal, self);
          },
          "HandFit: angles, pose, scale, residuals, keypoints.")
      .def_property_readonly("scale", [](const FittedHand& h) { return h.fit.scale; })
      .def_property_readonly("handedness",
                             [](const FittedHand& h) { return handedness_name(h.fit.handedness); })
      .def_property_readonly(
          "keypoints",
          [](py::object self) {
            return rows_of<Eigen::Vector3d>(self.cast<const FittedHand&>().fit.keypoints, self);
          },
          "float64 (21, 3) [m]: fit.keypoints.")
      .def("__repr__", [](const FittedHand& h) {
        return "FittedHand(gesture='" + h.gesture + "', handedness='" +
               handedness_name(h.fit.handedness) + "', scale=" + std::to_string(h.fit.scale) + ")";
      });

  py::class_<Track>(m, "Track", "A tracked thing: the hand, or the object.")
      .def_readonly("role", &Track::role, "'hand' or 'object'.")
      .def_readonly("template", &Track::template_name,
                    "What names it: the fitted gesture where the fit succeeded (label='fitted', "
                    "the default), else matched_template.")
      .def_readonly("matched_template", &Track::matched_template, "The chosen template.")
      .def_property_readonly(
          "T_camera_model", [](const Track& t) { return matrix_of(t.T_camera_model); },
          "(4, 4): the chosen template's model frame in the camera frame.")
      .def_readonly("rmse", &Track::rmse, "[m] the chosen template's.")
      .def_readonly("score", &Track::score, "[m] the chosen template's.")
      .def_readonly("fitness", &Track::fitness, "The chosen template's.")
      .def_property_readonly(
          "candidates",
          [](py::object self) { return items_of(self.cast<const Track&>().candidates, self); },
          "[Candidate]: every template of the track's set, with its probability.")
      .def_readonly("cluster", &Track::cluster, "The cluster it was matched to.")
      .def_property_readonly(
          "hand",
          [](py::object self) -> py::object {
            const auto& h = self.cast<const Track&>().hand;
            if (!h)
              return py::none();
            return py::cast(&*h, py::return_value_policy::reference_internal, self);
          },
          "FittedHand, or None (an object track, or no fit).")
      .def("__repr__", [](const Track& t) {
        return "Track(role='" + t.role + "', template='" + t.template_name +
               "', rmse=" + std::to_string(t.rmse) + ")";
      });

  py::class_<FrameResult>(m, "FrameResult", "What a frame gave: the state and the tracks.")
      .def_readonly("frame", &FrameResult::frame, "Frames since the start (or reset).")
      .def_property_readonly(
          "state", [](const FrameResult& r) { return state_name(r.state); },
          "'empty', 'searching', 'tracking', 'interaction' or 'lost'.")
      .def_property_readonly(
          "tracks",
          [](py::object self) { return items_of(self.cast<const FrameResult&>().tracks, self); },
          "[Track]: empty when nothing is tracked.")
      .def(
          "track",
          [](py::object self, const std::string& role) -> py::object {
            const Track* t = self.cast<const FrameResult&>().track(role);
            if (t == nullptr)
              return py::none();
            return py::cast(t, py::return_value_policy::reference_internal, self);
          },
          py::arg("role"), "track(role) -> Track or None: the 'hand' or the 'object' track.")
      .def_readonly("cluster_count", &FrameResult::cluster_count,
                    "Clusters that could be a hand or an object.")
      .def_property_readonly(
          "timings_ms",
          [](const FrameResult& r) {
            py::dict d;
            d["planes"] = r.timings_ms.planes;
            d["clusters"] = r.timings_ms.clusters;
            d["matching"] = r.timings_ms.matching;
            d["total"] = r.timings_ms.total;
            return d;
          },
          "dict [ms]: planes, clusters, matching, total.")
      .def("__repr__", [](const FrameResult& r) {
        return "FrameResult(frame=" + std::to_string(r.frame) + ", state='" + state_name(r.state) +
               "', tracks=" + std::to_string(r.tracks.size()) + ")";
      });
}

MatchMode mode_of(const std::string& mode) {
  if (mode == "gestures")
    return MatchMode::gestures;
  if (mode == "grasping")
    return MatchMode::grasping;
  if (mode == "auto")
    return MatchMode::automatic;
  throw py::value_error("mode: 'gestures', 'grasping' or 'auto', not '" + mode + "'");
}

LabelSource label_of(const std::string& label) {
  if (label == "fitted")
    return LabelSource::fitted;
  if (label == "template")
    return LabelSource::template_;
  throw py::value_error("label: 'fitted' or 'template', not '" + label + "'");
}

/// The whole pipeline over the library's templates (the right hand's and the mirrored left
/// hand's, rendered once) or the caller's.
class PyEstimator {
 public:
  PyEstimator(const std::optional<std::vector<std::string>>& gestures, const std::string& mode,
              int num_threads, std::uint64_t seed, double template_distance, bool planes,
              bool left_hands, const std::optional<TemplateSet>& templates,
              const std::optional<TemplateSet>& left_templates, const std::string& label,
              bool fit) {
    EstimatorParams ep;
    ep.clock = [] {
      return std::chrono::duration<double, std::milli>(
                 std::chrono::steady_clock::now().time_since_epoch())
          .count();
    };
    ep.matcher.num_threads = num_threads;
    ep.matcher.seed = seed;
    ep.matcher.mode = mode_of(mode);
    ep.matcher.fit.label = label_of(label);
    ep.matcher.fit.enabled = fit;
    if (!planes)
      ep.planes.max_planes = 0;  // nothing planar behind the hand
    // The paper's three gestures from the library's templates; every gesture of your own.
    const std::vector<std::string> paper{"palm", "gun", "fist"};
    ep.matcher.gestures = gestures ? *gestures : templates ? std::vector<std::string>{} : paper;
    const auto library = [&](const char* hand) {
      TemplateSet all = builtin_templates(std::nullopt, hand, template_distance, false, 0, 0, 1.0);
      if (ep.matcher.mode != MatchMode::gestures)
        return all;  // objects and interactions too
      TemplateSet set;
      for (const auto& t : all.templates)
        if (std::find(ep.matcher.gestures.begin(), ep.matcher.gestures.end(), t.name) !=
            ep.matcher.gestures.end())
          set.add(t);
      return set;
    };
    est_ = std::make_unique<HandPoseEstimator>(templates ? *templates : library("right"), ep);
    if (left_templates)
      est_->set_left_templates(*left_templates);
    else if (left_hands && !templates)
      est_->set_left_templates(library("left"));
  }

  void set_view(double fx, double fy, double cx, double cy, int width, int height) {
    const std::lock_guard lock(busy_);
    est_->set_view(FitView{fx, fy, cx, cy, width, height});
  }
  void reset() {
    const std::lock_guard lock(busy_);
    est_->reset();
  }

  FrameResult process(const py::handle& cloud, const py::object& stamp) {
    const Points p = points_of(cloud, "cloud");
    const std::optional<double> t =
        stamp.is_none() ? std::nullopt : std::optional(stamp.cast<double>());
    py::gil_scoped_release free;
    const std::lock_guard lock(busy_);
    return visit(p, [&](const auto& v) { return t ? est_->process(v, *t) : est_->process(v); });
  }

 private:
  std::unique_ptr<HandPoseEstimator> est_;
  /// Python threads calling one estimator take turns (the GIL is released in process()).
  std::mutex busy_;
};

}  // namespace

void bind_estimator(py::module_& m) {
  bind_results(m);
  py::class_<PyEstimator>(m, "HandPoseEstimator",
                          "The whole frame: background planes removed, clusters, the "
                          "templates matched and the hand fitted, frame after frame.")
      .def(py::init<const std::optional<std::vector<std::string>>&, const std::string&, int,
                    std::uint64_t, double, bool, bool, const std::optional<TemplateSet>&,
                    const std::optional<TemplateSet>&, const std::string&, bool>(),
           py::arg("gestures") = py::none(), py::arg("mode") = "gestures",
           py::arg("num_threads") = 2, py::arg("seed") = 1, py::arg("template_distance") = 1.8,
           py::arg("planes") = true, py::arg("left_hands") = true,
           py::arg("templates") = py::none(), py::arg("left_templates") = py::none(),
           py::arg("label") = "fitted", py::arg("fit") = true,
           "HandPoseEstimator(gestures=None, mode='gestures', num_threads=2, seed=1, "
           "template_distance=1.8, planes=True, left_hands=True, templates=None, "
           "left_templates=None, label='fitted', fit=True). gestures: the gesture templates "
           "tried (None: 'palm', 'gun', 'fist' of the library's, every gesture of your own "
           "templates); mode 'grasping' or 'auto' takes every template (objects, interaction "
           "poses); template_distance [m]: where the library's templates are rendered; planes: "
           "remove planar background; left_hands: also track a left hand (the library's "
           "mirrored templates); templates, left_templates: TemplateSets of your own; label: "
           "what Track.template reports, 'fitted' (the fitted hand's finger states) or "
           "'template' (the paper's); fit: fit the 26-DoF hand. The same seed and input give "
           "the same result for every num_threads. Python threads sharing one estimator take "
           "turns; one estimator per thread runs them side by side.")
      .def("set_view", &PyEstimator::set_view, py::arg("fx"), py::arg("fy"), py::arg("cx"),
           py::arg("cy"), py::arg("width"), py::arg("height"),
           "set_view(fx, fy, cx, cy, width, height): the camera the next organised clouds come "
           "from [px], for the fitted hand.")
      .def("reset", &PyEstimator::reset, "Forgets the tracks; the next frame searches afresh.")
      .def("process", &PyEstimator::process, py::arg("cloud"), py::arg("stamp") = py::none(),
           "process(cloud, stamp=None) -> FrameResult: one frame ((N, 3) or organised "
           "(H, W, 3) points [m], NaN holes) at time stamp [s] (default: 1/30 s after the "
           "last).");
}

}  // namespace handpose::python
