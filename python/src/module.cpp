// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// The Python module `handpose` (issue 25): NumPy arrays in and out, read in place through the
// point-cloud concept (StridedPoints) where their layout allows, the GIL released around the
// work, the C++ parameters as keyword arguments with their defaults and their messages.
#include <string>

#include <handpose/core/version.hpp>
#include <handpose/model/hand_pose.hpp>

#include "bindings.hpp"

PYBIND11_MODULE(handpose, m) {
  namespace py = pybind11;
  m.doc() =
      "handpose: 3-D hand (and grasped object) pose from depth-camera point clouds. Points are "
      "NumPy arrays of shape (N, 3) or (H, W, 3), float32 or float64, in metres, read in place "
      "where each point's coordinates are adjacent; poses are (4, 4) float64 arrays.";
  m.attr("__version__") = std::to_string(HANDPOSE_VERSION_MAJOR) + "." +
                          std::to_string(HANDPOSE_VERSION_MINOR) + "." +
                          std::to_string(HANDPOSE_VERSION_PATCH);
  py::list dofs;
  for (int d = 0; d < handpose::dof_count; ++d)
    dofs.append(handpose::dof_name(static_cast<handpose::Dof>(d)));
  m.add_object("dof_names", dofs);

  handpose::python::bind_search(m);
  handpose::python::bind_registration(m);
  handpose::python::bind_segmentation(m);
  handpose::python::bind_depth(m);
  handpose::python::bind_templates(m);
  handpose::python::bind_estimator(m);
  handpose::python::bind_synth(m);
}
