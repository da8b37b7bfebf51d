// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// The parts of the module `handpose`, one source file each, so they compile side by side.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <handpose/core/template_set.hpp>
#include <handpose/model/hand_model.hpp>

namespace handpose::python {

void bind_search(pybind11::module_& m);        ///< KdTree
void bind_registration(pybind11::module_& m);  ///< estimate_rigid, icp, stochastic_icp
void bind_segmentation(pybind11::module_& m);  ///< planes, clusters, voxels
void bind_templates(pybind11::module_& m);     ///< Template, TemplateSet
void bind_estimator(pybind11::module_& m);     ///< HandPoseEstimator and its results
void bind_synth(pybind11::module_& m);         ///< handpose.synth: the synthetic world
void bind_depth(pybind11::module_& m);         ///< depth_to_cloud

/// "right" or "left".
/// @throws pybind11::value_error naming `handedness` for another name
Handedness handedness_of(const std::string& name);

/// The library's templates as synth::make_templates renders them; only those named (in the
/// library's order) when `names` is given.
/// @throws std::invalid_argument for an unknown name or invalid parameters
TemplateSet builtin_templates(const std::optional<std::vector<std::string>>& names,
                              const std::string& handedness, double distance, bool noisy,
                              std::uint64_t seed, std::size_t max_points, double hand_scale);

}  // namespace handpose::python
