// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// The report's 3-D view: the snapshot frames' tracked points, matched templates and fitted
// skeletons as a script of data (views.js) and a small viewer of its own (view.js) that turns
// them with the mouse on a 2-D canvas. Both are files of the report, so it opens offline.
#pragma once

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace track_kinect {

/// One frame for the 3-D view: points [m, camera frame], each list x, y, z, x, y, z, ...
struct View3d {
  long frame = 0;
  std::vector<float> cloud, model, skeleton;  ///< skeleton: the 21 keypoints, or empty
};

/// The viewer: drag to turn, wheel to zoom, a button per frame. Points are drawn as squares
/// (the cloud grey-blue, the templates green), the skeleton as red lines.
inline constexpr const char* view_script = R"JS((function () {
  const views = window.HANDPOSE_VIEWS || [];
  const canvas = document.getElementById('view3d');
  if (!canvas || views.length === 0) return;
  const ctx = canvas.getContext('2d');
  let current = 0, yaw = 0.6, pitch = -0.3, zoom = 1, drag = null;
  const bones = [];
  for (let f = 0; f < 5; ++f) {
    bones.push([0, 1 + 4 * f]);
    for (let j = 1; j < 4; ++j) bones.push([4 * f + j, 4 * f + j + 1]);
  }
  function frame(v) {  // the centre and size of what is shown: the template's, else the cloud's
    if (v.centre) return;
    const p = v.model.length > 0 ? v.model : v.cloud;
    const c = [0, 0, 0], n = p.length / 3;
    for (let i = 0; i < p.length; ++i) c[i % 3] += p[i] / n;
    let r = 1e-3;
    for (let i = 0; i < p.length; i += 3)
      r = Math.max(r, 1.3 * Math.hypot(p[i] - c[0], p[i + 1] - c[1], p[i + 2] - c[2]));
    v.centre = c;
    v.radius = r;
  }
  function draw() {
    const v = views[current];
    frame(v);
    const w = canvas.width, h = canvas.height;
    ctx.fillStyle = '#141414';
    ctx.fillRect(0, 0, w, h);
    const cy = Math.cos(yaw), sy = Math.sin(yaw), cp = Math.cos(pitch), sp = Math.sin(pitch);
    const s = 0.45 * zoom * Math.min(w, h) / v.radius;
    const at = (p, i) => {
      const x = p[i] - v.centre[0], y = p[i + 1] - v.centre[1], z = p[i + 2] - v.centre[2];
      const x1 = cy * x + sy * z, z1 = -sy * x + cy * z;
      return [w / 2 + s * x1, h / 2 + s * (cp * y - sp * z1)];
    };
    const points = (p, colour) => {
      ctx.fillStyle = colour;
      for (let i = 0; i < p.length; i += 3) {
        const q = at(p, i);
        ctx.fillRect(q[0] - 1, q[1] - 1, 2.5, 2.5);
      }
    };
    points(v.cloud, '#7a9fd6');
    points(v.model, '#3ce650');
    if (v.skeleton.length === 63) {
      ctx.strokeStyle = '#fa463c';
      ctx.lineWidth = 2;
      for (const [a, b] of bones) {
        const p = at(v.skeleton, 3 * a), q = at(v.skeleton, 3 * b);
        ctx.beginPath();
        ctx.moveTo(p[0], p[1]);
        ctx.lineTo(q[0], q[1]);
        ctx.stroke();
      }
    }
    ctx.fillStyle = '#ddd';
    ctx.font = '13px sans-serif';
    ctx.fillText('frame ' + v.frame + ' (drag to turn, wheel to zoom)', 10, 20);
  }
  canvas.addEventListener('mousedown', e => { drag = [e.clientX, e.clientY]; });
  window.addEventListener('mouseup', () => { drag = null; });
  window.addEventListener('mousemove', e => {
    if (!drag) return;
    yaw += 0.01 * (e.clientX - drag[0]);
    pitch += 0.01 * (e.clientY - drag[1]);
    drag = [e.clientX, e.clientY];
    draw();
  });
  canvas.addEventListener('wheel', e => {
    e.preventDefault();
    zoom *= e.deltaY < 0 ? 1.1 : 1 / 1.1;
    draw();
  }, {passive: false});
  const buttons = document.getElementById('view3d-frames');
  views.forEach((v, k) => {
    const b = document.createElement('button');
    b.textContent = 'frame ' + v.frame;
    b.onclick = () => { current = k; draw(); };
    buttons.appendChild(b);
  });
  draw();
})();
)JS";

/// Writes `views` as views.js (window.HANDPOSE_VIEWS) and the viewer as view.js into `dir`.
/// @throws std::runtime_error naming the file that cannot be written
inline void write_views(const std::string& dir, const std::vector<View3d>& views) {
  std::ofstream data(dir + "/views.js");
  const auto list = [&](const std::vector<float>& v) {
    data << '[';
    char buf[32];
    for (std::size_t i = 0; i < v.size(); ++i) {
      std::snprintf(buf, sizeof buf, "%s%.4f", i ? "," : "", static_cast<double>(v[i]));
      data << buf;
    }
    data << ']';
  };
  data << "window.HANDPOSE_VIEWS = [\n";
  for (const View3d& v : views) {
    data << "{\"frame\": " << v.frame << ", \"cloud\": ";
    list(v.cloud);
    data << ", \"model\": ";
    list(v.model);
    data << ", \"skeleton\": ";
    list(v.skeleton);
    data << "},\n";
  }
  data << "];\n";
  data.flush();
  if (!data)
    throw std::runtime_error(dir + "/views.js: cannot write");
  std::ofstream script(dir + "/view.js");
  script << view_script;
  script.flush();
  if (!script)
    throw std::runtime_error(dir + "/view.js: cannot write");
}

}  // namespace track_kinect
