// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// handpose.estimate_rigid, icp, stochastic_icp and their results.
#include <optional>
#include <string>

#include <handpose/registration/icp.hpp>
#include <handpose/registration/rigid.hpp>
#include <handpose/registration/stochastic_icp.hpp>

#include "bindings.hpp"
#include "kdtree.hpp"

namespace handpose::python {

namespace {

/// The data an ICP registers onto: the caller's KdTree, or one built over the array given.
class DataTree {
 public:
  explicit DataTree(const py::object& data) {
    if (py::isinstance<PyKdTree>(data)) {
      tree_ = &data.cast<const PyKdTree&>();
    } else {
      own_.emplace(data, 10);
      tree_ = &*own_;
    }
  }
  [[nodiscard]] const Tree& tree() const { return tree_->tree(); }

 private:
  std::optional<PyKdTree> own_;
  const PyKdTree* tree_ = nullptr;
};

std::string icp_repr(const IcpResult& r) {
  return "IcpResult(status='" + status_of(r.status) + "', rmse=" + std::to_string(r.rmse) +
         ", fitness=" + std::to_string(r.fitness) + ", iterations=" + std::to_string(r.iterations) +
         ")";
}

void bind_results(py::module_& m) {
  py::class_<RigidFit>(m, "RigidFit", "What estimate_rigid() found: target ~ scale R source + t.")
      .def_property_readonly(
          "T_target_source", [](const RigidFit& f) { return matrix_of(f.T_target_source); },
          "(4, 4) float64: the rotation R and translation t [m].")
      .def_readonly("scale", &RigidFit::scale, "1 unless scaling was asked for.")
      .def_readonly("residual", &RigidFit::residual, "[m^2] sum of squared residuals.")
      .def_readonly("rmse", &RigidFit::rmse, "[m] root mean square residual.")
      .def_readonly("used_pairs", &RigidFit::used_pairs, "Finite pairs used.")
      .def_readonly("skipped_nonfinite", &RigidFit::skipped_nonfinite,
                    "Pairs with a non-finite point.")
      .def_property_readonly(
          "status", [](const RigidFit& f) { return status_of(f.status); },
          "'ok', 'too_few_points' or 'degenerate'.")
      .def("__repr__", [](const RigidFit& f) {
        return "RigidFit(status='" + status_of(f.status) + "', rmse=" + std::to_string(f.rmse) +
               ", scale=" + std::to_string(f.scale) + ")";
      });

  py::class_<IcpResult>(m, "IcpResult", "What icp() or stochastic_icp() found.")
      .def_property_readonly(
          "T_target_source", [](const IcpResult& r) { return matrix_of(r.T_target_source); },
          "(4, 4) float64: the model -> data pose.")
      .def_readonly("rmse", &IcpResult::rmse, "[m] RMS correspondence distance at the pose.")
      .def_readonly("fitness", &IcpResult::fitness,
                    "Share of the finite model points with a correspondence, in [0, 1].")
      .def_readonly("iterations", &IcpResult::iterations, "Closed-form updates applied.")
      .def_readonly("converged", &IcpResult::converged,
                    "The stopping rule fired before max_iterations.")
      .def_readonly("correspondences", &IcpResult::correspondences,
                    "Model points with a correspondence at the end.")
      .def_readonly("skipped_nonfinite", &IcpResult::skipped_nonfinite, "Non-finite model points.")
      .def_readonly("best_restart", &IcpResult::best_restart,
                    "stochastic_icp: the restart that was refined (-1 for icp).")
      .def_property_readonly(
          "status", [](const IcpResult& r) { return status_of(r.status); },
          "'ok', 'too_few_points' or 'degenerate'.")
      .def("__repr__", &icp_repr);
}

}  // namespace

void bind_registration(py::module_& m) {
  bind_results(m);

  m.def(
      "estimate_rigid",
      [](const py::handle& source, const py::handle& target, bool scaling) {
        const Points s = points_of(source, "source"), t = points_of(target, "target");
        const RigidParams params{.scaling = scaling ? Scaling::uniform : Scaling::none};
        py::gil_scoped_release free;
        return std::visit(
            [&](const auto& a, const auto& b) { return estimate_rigid(a, b, params); }, s.view,
            t.view);
      },
      py::arg("source"), py::arg("target"), py::arg("scaling") = false,
      "estimate_rigid(source, target, scaling=False) -> RigidFit: the least-squares rigid "
      "motion (with a uniform scale if scaling) taking source[i] to target[i], (N, 3) each "
      "(Kabsch / Umeyama).");

  const IcpParams icp_defaults{};
  m.def(
      "icp",
      [](const py::handle& model, const py::object& data, const py::object& initial,
         int max_iterations, double tolerance, double max_correspondence_distance,
         double trim_fraction, double motion_tolerance, bool acceleration, int num_threads) {
        IcpParams params;
        params.max_iterations = max_iterations;
        params.tolerance = tolerance;
        params.max_correspondence_distance = max_correspondence_distance;
        params.trim_fraction = trim_fraction;
        params.motion_tolerance = motion_tolerance;
        params.acceleration = acceleration;
        params.num_threads = num_threads;
        const Eigen::Isometry3d T0 = pose_of(initial, "initial");
        const Points mv = points_of(model, "model");
        const DataTree tree(data);
        py::gil_scoped_release free;
        return std::visit(
            [&](const auto& mview, const auto& t) { return icp(mview, t, params, T0); }, mv.view,
            tree.tree());
      },
      py::arg("model"), py::arg("data"), py::arg("initial") = py::none(),
      py::arg("max_iterations") = icp_defaults.max_iterations,
      py::arg("tolerance") = icp_defaults.tolerance,
      py::arg("max_correspondence_distance") = icp_defaults.max_correspondence_distance,
      py::arg("trim_fraction") = icp_defaults.trim_fraction,
      py::arg("motion_tolerance") = icp_defaults.motion_tolerance,
      py::arg("acceleration") = icp_defaults.acceleration,
      py::arg("num_threads") = icp_defaults.num_threads,
      "icp(model, data, initial=None, ...) -> IcpResult: point-to-point ICP of the model "
      "(N, 3) onto the data ((M, 3) array, or a KdTree of it) from the initial (4, 4) pose "
      "(None: the identity). max_iterations: updates at most; tolerance: relative RMSE change "
      "that stops; max_correspondence_distance [m]; trim_fraction: the worst share of pairs "
      "dropped per iteration; motion_tolerance [m]: a smaller update stops; acceleration: "
      "extrapolate along the motion; num_threads: 0 = all cores.");

  const StochasticIcpParams sd{};
  m.def(
      "stochastic_icp",
      [](const py::handle& model, const py::object& data, const py::object& prior, int restarts,
         int restart_iterations, int refine_iterations, double translation_sigma, double tolerance,
         std::uint64_t seed, int num_threads, double max_rotation,
         double max_correspondence_distance, std::size_t restart_model_points,
         double motion_tolerance, int keep_restarts, int screen_iterations, bool acceleration) {
        StochasticIcpParams params;
        params.restarts = restarts;
        params.restart_iterations = restart_iterations;
        params.refine_iterations = refine_iterations;
        params.translation_sigma = translation_sigma;
        params.tolerance = tolerance;
        params.seed = seed;
        params.num_threads = num_threads;
        params.max_rotation = max_rotation;
        params.max_correspondence_distance = max_correspondence_distance;
        params.restart_model_points = restart_model_points;
        params.motion_tolerance = motion_tolerance;
        params.keep_restarts = keep_restarts;
        params.screen_iterations = screen_iterations;
        params.acceleration = acceleration;
        const std::optional<Eigen::Isometry3d> T0 =
            prior.is_none() ? std::nullopt : std::optional(pose_of(prior, "prior"));
        const Points mv = points_of(model, "model");
        const DataTree tree(data);
        py::gil_scoped_release free;
        return std::visit(
            [&](const auto& mview, const auto& t) {
              return T0 ? stochastic_icp(mview, t, params, *T0) : stochastic_icp(mview, t, params);
            },
            mv.view, tree.tree());
      },
      py::arg("model"), py::arg("data"), py::arg("prior") = py::none(),
      py::arg("restarts") = sd.restarts, py::arg("restart_iterations") = sd.restart_iterations,
      py::arg("refine_iterations") = sd.refine_iterations,
      py::arg("translation_sigma") = sd.translation_sigma, py::arg("tolerance") = sd.tolerance,
      py::arg("seed") = sd.seed, py::arg("num_threads") = sd.num_threads,
      py::arg("max_rotation") = sd.max_rotation,
      py::arg("max_correspondence_distance") = sd.max_correspondence_distance,
      py::arg("restart_model_points") = sd.restart_model_points,
      py::arg("motion_tolerance") = sd.motion_tolerance,
      py::arg("keep_restarts") = sd.keep_restarts,
      py::arg("screen_iterations") = sd.screen_iterations,
      py::arg("acceleration") = sd.acceleration,
      "stochastic_icp(model, data, prior=None, ...) -> IcpResult: the paper's random-restart "
      "ICP (Algorithm 1) of the model (N, 3) onto the data (array or KdTree), needing no "
      "initial pose: `restarts` random rotations (within max_rotation [rad] of the prior's, "
      "uniform on SO(3) without one) and Gaussian offsets of translation_sigma [m] about the "
      "data's centroid, restart_iterations ICP each on restart_model_points model points, the "
      "best refined over refine_iterations. The same seed gives the same result for every "
      "num_threads.");
}

}  // namespace handpose::python
