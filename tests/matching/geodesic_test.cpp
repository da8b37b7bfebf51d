// SPDX-License-Identifier: BSD-3-Clause
// The geodesic extremity behind a wide cluster's second front (matching/geodesic.hpp): the end
// of a surface farthest from a source along it, not the point farthest in a straight line
// or nearest the camera.
#include <vector>

#include <handpose/matching/geodesic.hpp>
#include <support/catch.hpp>

using handpose::detail::geodesic_extremity;

namespace {

// A grid of points 5 mm apart on the rectangle [x0, x1] x [y0, y1] at depth z.
void add_patch(std::vector<Eigen::Vector3f>& out, float x0, float x1, float y0, float y1, float z) {
  for (float x = x0; x <= x1 + 1e-6f; x += 0.005f) {
    for (float y = y0; y <= y1 + 1e-6f; y += 0.005f)
      out.emplace_back(x, y, z);
  }
}

// A body 40 x 50 cm at 0.6 m, a knee 10 cm nearer the camera below its corner (joined to it
// by a slope), and an arm 4 cm wide held out 35 cm to its left, ending at x = -0.55.
std::vector<Eigen::Vector3f> body_with_arm() {
  std::vector<Eigen::Vector3f> pts;
  add_patch(pts, -0.20f, 0.20f, -0.25f, 0.25f, 0.60f);
  for (float y = 0.25f; y <= 0.35f; y += 0.005f)
    add_patch(pts, 0.10f, 0.20f, y, y, 0.60f - (y - 0.25f));  // down to 0.5 m at y = 0.35
  add_patch(pts, -0.55f, -0.20f, -0.02f, 0.02f, 0.60f);
  return pts;
}

}  // namespace

TEST_CASE("the geodesic extremity of a body with an arm held out is the arm's end",
          "[search][geodesic]") {
  const auto pts = body_with_arm();
  const Eigen::Vector3f centre(0.0f, 0.0f, 0.6f);
  const Eigen::Vector3f end = geodesic_extremity(pts, centre, 0.02, 0.04);
  CHECK((end - Eigen::Vector3f(-0.55f, 0.0f, 0.6f)).norm() < 0.03f);
  // Not the point nearest the camera, the knee: about 0.46 m from the centre along the
  // surface, against the arm's 0.55 m. From the body's top left corner (y points down) the
  // far end is the knee instead: about 0.72 m along the surface, the arm's end 0.58 m.
  const Eigen::Vector3f from_corner =
      geodesic_extremity(pts, Eigen::Vector3f(-0.2f, -0.25f, 0.6f), 0.02, 0.04);
  CHECK(from_corner.y() > 0.3f);
}

TEST_CASE("the geodesic extremity follows the surface: a piece it cannot reach does not count",
          "[search][geodesic]") {
  auto pts = body_with_arm();
  // A patch 10 cm beyond the arm's end, not linked to it (gap > link).
  add_patch(pts, -0.80f, -0.65f, -0.02f, 0.02f, 0.60f);
  const Eigen::Vector3f end =
      geodesic_extremity(pts, Eigen::Vector3f(0.0f, 0.0f, 0.6f), 0.02, 0.04);
  CHECK((end - Eigen::Vector3f(-0.55f, 0.0f, 0.6f)).norm() < 0.03f);
  // With a link that bridges the gap it is reached, and is the end.
  const Eigen::Vector3f bridged =
      geodesic_extremity(pts, Eigen::Vector3f(0.0f, 0.0f, 0.6f), 0.02, 0.15);
  CHECK(bridged.x() < -0.75f);
}

TEST_CASE("the geodesic extremity of no points is the source; of one point, that point",
          "[search][geodesic]") {
  const std::vector<Eigen::Vector3f> none;
  const Eigen::Vector3f s(1.0f, 2.0f, 3.0f);
  CHECK(geodesic_extremity(none, s, 0.02, 0.04) == s);
  const std::vector<Eigen::Vector3f> one{Eigen::Vector3f(0.1f, 0.2f, 0.5f)};
  CHECK((geodesic_extremity(one, s, 0.02, 0.04) - one[0]).norm() < 1e-6f);
}
