// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// handpose.depth_to_cloud: a depth image as an organised cloud.
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "arrays.hpp"
#include "bindings.hpp"

namespace handpose::python {

namespace {

/// An organised cloud [m] from a depth image: NaN where there is no depth.
template <class D>
py::array_t<float> depth_cloud(
    const py::array_t<D, py::array::c_style | py::array::forcecast>& depth, double fx, double fy,
    double cx, double cy, double scale, double max_depth) {
  const py::ssize_t h = depth.shape(0), w = depth.shape(1);
  py::array_t<float> out({h, w, py::ssize_t{3}});
  const D* in = depth.data();
  float* o = out.mutable_data();
  py::gil_scoped_release free;
  for (py::ssize_t v = 0; v < h; ++v) {
    for (py::ssize_t u = 0; u < w; ++u) {
      const double z = static_cast<double>(in[v * w + u]) * scale;
      float* q = o + 3 * (v * w + u);
      if (!(z > 0.0) || !(z < max_depth)) {
        q[0] = q[1] = q[2] = std::numeric_limits<float>::quiet_NaN();
        continue;
      }
      q[0] = static_cast<float>((static_cast<double>(u) - cx) * z / fx);
      q[1] = static_cast<float>((static_cast<double>(v) - cy) * z / fy);
      q[2] = static_cast<float>(z);
    }
  }
  return out;
}

}  // namespace

void bind_depth(py::module_& m) {
  m.def(
      "depth_to_cloud",
      [](const py::array& depth, double fx, double fy, double cx, double cy, double depth_scale,
         double max_depth) -> py::array_t<float> {
        if (depth.ndim() != 2)
          throw py::value_error("depth: expected shape (H, W), got " +
                                std::string(py::str(depth.attr("shape"))));
        const auto positive = [](double x) { return x > 0.0 && std::isfinite(x); };
        if (!positive(fx) || !positive(fy))
          throw py::value_error("fx, fy: must be > 0 and finite");
        if (!std::isfinite(cx) || !std::isfinite(cy))
          throw py::value_error("cx, cy: must be finite");
        if (!positive(depth_scale))
          throw py::value_error("depth_scale: must be > 0 and finite");
        if (!(max_depth > 0.0))
          throw py::value_error("max_depth: must be > 0");
        if (depth.dtype().is(py::dtype::of<std::uint16_t>()))
          return depth_cloud<std::uint16_t>(depth, fx, fy, cx, cy, depth_scale, max_depth);
        if (depth.dtype().is(py::dtype::of<float>()))
          return depth_cloud<float>(depth, fx, fy, cx, cy, depth_scale, max_depth);
        if (depth.dtype().is(py::dtype::of<double>()))
          return depth_cloud<double>(depth, fx, fy, cx, cy, depth_scale, max_depth);
        throw py::type_error("depth: dtype must be uint16, float32 or float64, not " +
                             std::string(py::str(depth.dtype())));
      },
      py::arg("depth"), py::arg("fx"), py::arg("fy"), py::arg("cx"), py::arg("cy"),
      py::arg("depth_scale") = 0.001,
      py::arg("max_depth") = std::numeric_limits<double>::infinity(),
      "depth_to_cloud(depth, fx, fy, cx, cy, depth_scale=0.001, max_depth=inf) -> float32 "
      "(H, W, 3): the organised cloud [m] of a depth image (H, W) (uint16 or float, metres "
      "per unit depth_scale) by the pinhole fx, fy, cx, cy [px]; NaN where the depth is 0 or "
      "at or past max_depth [m].");
}

}  // namespace handpose::python
