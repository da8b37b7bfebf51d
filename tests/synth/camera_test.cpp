// SPDX-License-Identifier: BSD-3-Clause
#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>
#include <vector>

#include <handpose/core/random.hpp>
#include <handpose/synth.hpp>
#include <support/catch.hpp>

using namespace handpose::synth;
using Eigen::Vector3d;

namespace {

const Vector3d O = Vector3d::Zero();
const Vector3d Z = Vector3d::UnitZ();

// A wall facing the camera at distance z.
Scene wall_at(double z) {
  Scene s;
  s.add(Primitive::plane({0.0, 0.0, z}, {0.0, 0.0, -1.0}, Label::wall));
  return s;
}

// The ideal Kinect at a smaller resolution (same focal length).
DepthCamera small_ideal(int width, int height) {
  DepthCamera cam = DepthCamera{}.ideal();
  cam.width = width;
  cam.height = height;
  cam.cx = (width - 1) / 2.0;
  cam.cy = (height - 1) / 2.0;
  return cam;
}

// Sample standard deviation of the depth in the central 101 x 101 pixels.
double central_depth_sigma(const DepthFrame& f) {
  std::vector<double> z;
  for (int v = f.height / 2 - 50; v <= f.height / 2 + 50; ++v) {
    for (int u = f.width / 2 - 50; u <= f.width / 2 + 50; ++u) {
      const auto& p = f.points[static_cast<std::size_t>(v * f.width + u)];
      if (p.allFinite())
        z.push_back(p.z());
    }
  }
  double mean = 0.0;
  for (const double x : z)
    mean += x / static_cast<double>(z.size());
  double var = 0.0;
  for (const double x : z)
    var += (x - mean) * (x - mean) / static_cast<double>(z.size() - 1);
  return std::sqrt(var);
}

}  // namespace

TEST_CASE("ray casting every primitive agrees with the analytic answer", "[synth]") {
  SECTION("plane: infinite, a rectangle, parallel") {
    const auto p = Primitive::plane({0, 0, 2}, {0, 0, -1}, Label::wall);
    const auto h = p.intersect(O, Z);
    REQUIRE(h);
    CHECK(h->t == Approx(2.0));
    CHECK(h->normal.isApprox(-Z));
    CHECK_FALSE(p.intersect(O, Vector3d::UnitX()));
    CHECK_FALSE(p.intersect(O, -Z));
    const auto r =
        Primitive::plane({0, 0, 2}, {0, 0, -1}, Label::table, Vector3d::UnitX(), 0.1, 0.2);
    CHECK(r.intersect(O, Vector3d(0.04, 0.09, 1.0).normalized()));       // x 0.08, y 0.18 at z 2
    CHECK_FALSE(r.intersect(O, Vector3d(0.06, 0.0, 1.0).normalized()));  // x 0.12
    CHECK(p.intersect(O, Z, 1e-9, 1.9) == std::nullopt);                 // beyond t_max
  }
  SECTION("sphere") {
    const auto s = Primitive::sphere({0, 0, 2}, 0.5, Label::object);
    const auto h = s.intersect(O, Z);
    REQUIRE(h);
    CHECK(h->t == Approx(1.5));
    CHECK(h->normal.isApprox(-Z));
    CHECK_FALSE(
        s.intersect(O, Vector3d(0.3, 0.0, 1.0).normalized()));  // passes 0.57 from the centre
    const auto inside = s.intersect({0, 0, 2}, Z);
    REQUIRE(inside);
    CHECK(inside->t == Approx(0.5));
  }
  SECTION("capsule: side and cap") {
    const auto c = Primitive::capsule({-0.2, 0, 2}, {0.2, 0, 2}, 0.1, Label::hand);
    const auto side = c.intersect(O, Z);
    REQUIRE(side);
    CHECK(side->t == Approx(1.9));
    CHECK(side->normal.isApprox(-Z));
    const auto cap = c.intersect({1, 0, 2}, -Vector3d::UnitX());
    REQUIRE(cap);
    CHECK(cap->t == Approx(0.7));
    CHECK(cap->normal.isApprox(Vector3d::UnitX()));
  }
  SECTION("cylinder: side and flat end") {
    const auto c = Primitive::cylinder({0, -0.2, 2}, {0, 0.2, 2}, 0.1, Label::object);
    const auto side = c.intersect(O, Z);
    REQUIRE(side);
    CHECK(side->t == Approx(1.9));
    const auto end = c.intersect({0.05, -1, 2}, Vector3d::UnitY());
    REQUIRE(end);
    CHECK(end->t == Approx(0.8));
    CHECK(end->normal.isApprox(-Vector3d::UnitY()));
    CHECK_FALSE(c.intersect({0.15, -1, 2}, Vector3d::UnitY()));
  }
  SECTION("ellipsoid, turned") {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(std::numbers::pi / 2, Z).toRotationMatrix();
    const auto e = Primitive::ellipsoid({0, 0, 2}, R, {0.1, 0.2, 0.3}, Label::hand);
    const auto h = e.intersect(O, Z);
    REQUIRE(h);
    CHECK(h->t == Approx(1.7));
    // Along the camera's x the turned ellipsoid's semi-axis is 0.2.
    const auto x = e.intersect({1, 0, 2}, -Vector3d::UnitX());
    REQUIRE(x);
    CHECK(x->t == Approx(0.8));
  }
  SECTION("box, turned 45 degrees") {
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(std::numbers::pi / 4, Vector3d::UnitY()).toRotationMatrix();
    const auto b = Primitive::box({0, 0, 2}, R, {0.1, 0.1, 0.1}, Label::hand);
    const auto h = b.intersect(O, Z);
    REQUIRE(h);
    CHECK(h->t == Approx(2.0 - 0.1 * std::sqrt(2.0)));  // the front edge
    const auto face =
        Primitive::box({0, 0, 2}, Eigen::Matrix3d::Identity(), {0.1, 0.2, 0.3}, Label::hand)
            .intersect(O, Z);
    REQUIRE(face);
    CHECK(face->t == Approx(1.7));
    CHECK(face->normal.isApprox(-Z));
  }
  SECTION("random rays: every hit lies on the surface, every normal is a unit vector") {
    handpose::Rng rng(7);
    const Eigen::Matrix3d R = rng.rotation();
    const std::vector<Primitive> prims{
        Primitive::sphere({0.1, 0, 2}, 0.3, Label::object),
        Primitive::capsule({-0.2, 0.1, 2}, {0.2, -0.1, 2.1}, 0.1, Label::hand),
        Primitive::cylinder({-0.2, 0.1, 2}, {0.2, -0.1, 2.1}, 0.1, Label::hand),
        Primitive::ellipsoid({0, 0, 2}, R, {0.1, 0.2, 0.3}, Label::hand),
        Primitive::box({0, 0, 2}, R, {0.1, 0.2, 0.3}, Label::hand)};
    // The implicit distance to each surface at a point.
    const auto on_surface = [&](std::size_t k, const Vector3d& p) {
      const Primitive& q = prims[k];
      switch (k) {
        case 0:
          return std::abs((p - q.a()).norm() - q.radius()) < 1e-9;
        case 1: {
          const Vector3d ab = q.b() - q.a();
          const double s = std::clamp((p - q.a()).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
          return std::abs((p - q.a() - s * ab).norm() - q.radius()) < 1e-9;
        }
        case 2: {
          const Vector3d ab = q.b() - q.a();
          const double s = (p - q.a()).dot(ab) / ab.squaredNorm();
          const double r = (p - q.a() - s * ab).norm();
          const bool side = std::abs(r - q.radius()) < 1e-9 && s >= -1e-9 && s <= 1 + 1e-9;
          const bool end = (std::abs(s) < 1e-9 || std::abs(s - 1) < 1e-9) && r <= q.radius() + 1e-9;
          return side || end;
        }
        case 3: {
          const Vector3d l = (q.axes().transpose() * (p - q.a())).cwiseQuotient(q.half());
          return std::abs(l.norm() - 1.0) < 1e-9;
        }
        default: {
          const Vector3d l = (q.axes().transpose() * (p - q.a())).cwiseAbs() - q.half();
          return std::abs(l.maxCoeff()) < 1e-9;
        }
      }
    };
    int hits = 0;
    for (int i = 0; i < 2000; ++i) {
      const Vector3d d = (Vector3d(0.0, 0.0, 2.0) + 0.35 * rng.unit_vector()).normalized();
      for (std::size_t k = 0; k < prims.size(); ++k) {
        const auto h = prims[k].intersect(O, d);
        if (!h)
          continue;
        ++hits;
        CHECK(on_surface(k, h->t * d));
        CHECK(h->normal.norm() == Approx(1.0));
        CHECK(h->normal.dot(d) <= 1e-9);  // seen from outside: the normal faces the ray
      }
    }
    CHECK(hits > 2000);  // every shape is hit often (about a quarter of the rays each)
  }
  SECTION("bad shapes are rejected") {
    CHECK_THROWS_WITH(Primitive::sphere(O, -1.0, Label::object), Contains("radius"));
    CHECK_THROWS_WITH(Primitive::plane(O, Vector3d::Zero(), Label::wall), Contains("normal"));
    CHECK_THROWS_WITH(Primitive::box(O, 2.0 * Eigen::Matrix3d::Identity(), {1, 1, 1}, Label::hand),
                      Contains("orthonormal"));
    CHECK_THROWS_WITH(Primitive::cylinder(O, O, 0.1, Label::hand), Contains("axis"));
    CHECK_THROWS_WITH(Primitive::ellipsoid(O, Eigen::Matrix3d::Identity(), {1, 0, 1}, Label::hand),
                      Contains("half"));
  }
}

TEST_CASE("the default camera is a Kinect v1; bad parameters are rejected", "[synth]") {
  const DepthCamera cam;
  CHECK(cam.width == 640);
  CHECK(cam.height == 480);
  CHECK(cam.fx == 575.8);
  CHECK(cam.fy == 575.8);
  CHECK(cam.cx == 319.5);
  CHECK(cam.cy == 239.5);
  CHECK(cam.min_range == 0.5);
  CHECK(cam.max_range == 4.0);
  const Scene s = wall_at(2.0);
  DepthCamera bad = cam;
  bad.width = 0;
  CHECK_THROWS_WITH(bad.render(s, 0), Contains("width"));
  bad = cam;
  bad.fx = -1.0;
  CHECK_THROWS_WITH(bad.render(s, 0), Contains("fx"));
  bad = cam;
  bad.max_range = 0.1;
  CHECK_THROWS_WITH(bad.render(s, 0), Contains("min_range"));
  bad = cam;
  bad.sensor.hole_rate = 2.0;
  CHECK_THROWS_WITH(bad.render(s, 0), Contains("hole_rate"));
  bad = cam;
  bad.sensor.noise_scale = -1.0;
  CHECK_THROWS_WITH(bad.render(s, 0), Contains("noise_scale"));
  bad = cam;
  bad.sensor.max_incidence_deg = 0.0;
  CHECK_THROWS_WITH(bad.render(s, 0), Contains("max_incidence_deg"));
}

TEST_CASE("an ideal render is the exact surface, organised, with labels", "[synth]") {
  const DepthCamera cam = small_ideal(160, 120);
  Scene s = wall_at(2.0);
  s.add(Primitive::sphere({0.0, 0.0, 1.0}, 0.1, Label::object));
  const DepthFrame f = cam.render(s, 1);
  REQUIRE(f.points.size() == 160u * 120u);
  REQUIRE(f.labels.size() == f.points.size());
  std::size_t object = 0;
  for (int v = 0; v < f.height; ++v) {
    for (int u = 0; u < f.width; ++u) {
      const auto i = static_cast<std::size_t>(v * f.width + u);
      const Eigen::Vector3f& p = f.points[i];
      REQUIRE(p.allFinite());
      // The point is on pixel (u, v)'s ray.
      CHECK(cam.project(p.cast<double>()).x() == Approx(u).margin(1e-3));
      CHECK(cam.project(p.cast<double>()).y() == Approx(v).margin(1e-3));
      if (f.labels[i] == Label::object) {
        ++object;
        CHECK((p.cast<double>() - Vector3d(0, 0, 1)).norm() == Approx(0.1).margin(1e-5));
      } else {
        REQUIRE(f.labels[i] == Label::wall);
        CHECK(p.z() == Approx(2.0).margin(1e-6));
      }
    }
  }
  // The sphere's silhouette: a disc of angular radius asin(0.1), about 58 px at f = 575.8.
  const double r_px = 575.8 * std::tan(std::asin(0.1));
  CHECK(static_cast<double>(object) == Approx(std::numbers::pi * r_px * r_px).epsilon(0.05));
  CHECK(f.indices_of(Label::object).size() == object);
  // Out of range: nothing nearer than min_range returns.
  const DepthFrame near = cam.render(wall_at(0.4), 1);
  CHECK(near.finite_count() == 0);
  CHECK(std::all_of(near.labels.begin(), near.labels.end(),
                    [](Label l) { return l == Label::none; }));
}

TEST_CASE("axial noise on a flat wall matches the model at 1, 2 and 3 m", "[synth]") {
  DepthCamera cam;  // Kinect v1 with its sensor model, quantisation off to see the noise alone
  cam.sensor.quantise = false;
  cam.sensor.lateral_sigma_px = 0.0;
  for (const double z : {1.0, 2.0, 3.0}) {
    INFO("z = " << z);
    const double sigma = central_depth_sigma(cam.render(wall_at(z), 11));
    CHECK(sigma == Approx(1.425e-3 * z * z).epsilon(0.15));
  }
  cam.sensor.axial = AxialNoise::nguyen;
  const double sigma = central_depth_sigma(cam.render(wall_at(2.0), 12));
  CHECK(sigma == Approx(1.2e-3 + 1.9e-3 * 1.6 * 1.6).epsilon(0.15));
  cam.sensor.noise_scale = 0.0;
  CHECK(central_depth_sigma(cam.render(wall_at(2.0), 12)) < 1e-6);
}

TEST_CASE("depth quantisation: disparity steps of 1/8 pixel, about 9 mm apart at 1.8 m",
          "[synth]") {
  DepthCamera cam = DepthCamera{}.ideal();
  cam.sensor.quantise = true;
  // A wall turned 20 degrees about y: depth changes smoothly across the image.
  Scene s;
  const double a = 20.0 * std::numbers::pi / 180.0;
  s.add(Primitive::plane({0, 0, 1.8}, {std::sin(a), 0.0, -std::cos(a)}, Label::wall));
  const DepthFrame f = cam.render(s, 0);
  std::set<double> levels;
  for (const auto& p : f.points) {
    if (p.allFinite())
      levels.insert(static_cast<double>(p.z()));
  }
  // The step just above 1.8 m against the model z^2 * step / (f b).
  const auto hi = levels.lower_bound(1.8);
  REQUIRE(hi != levels.end());
  REQUIRE(hi != levels.begin());
  const double step = *hi - *std::prev(hi);
  const double model = 1.8 * 1.8 * 0.125 / (575.8 * 0.075);
  CHECK(step == Approx(model).epsilon(0.05));
  CHECK(step > 0.008);
  CHECK(step < 0.011);
}

TEST_CASE("the projector's shadow falls to the left of a foreground edge", "[synth]") {
  DepthCamera cam = DepthCamera{}.ideal();
  cam.sensor.shadows = true;
  Scene s = wall_at(2.0);
  s.add(Primitive::sphere({0.0, 0.0, 1.0}, 0.1, Label::object));
  const DepthFrame f = cam.render(s, 0);
  // The sphere's centre projects to u = cx; count the no-return pixels on each side.
  int left = 0, right = 0;
  for (int v = 0; v < f.height; ++v) {
    for (int u = 0; u < f.width; ++u) {
      if (f.points[static_cast<std::size_t>(v * f.width + u)].allFinite())
        continue;
      (u < cam.cx ? left : right) += 1;
    }
  }
  CHECK(left > 500);  // a crescent about 21 px wide at its widest
  CHECK(right == 0);
  cam.sensor.shadows = false;
  CHECK(cam.render(s, 0).finite_count() == f.points.size());
}

TEST_CASE("grazing surfaces give no return; holes at the requested rate", "[synth]") {
  DepthCamera cam = small_ideal(200, 150);
  // A floor 0.1 m below the axis: seen at more than 85 degrees from its normal far off.
  Scene s;
  s.add(Primitive::plane({0, 0.1, 0}, {0, -1, 0}, Label::table));
  const std::size_t all = cam.render(s, 0).finite_count();
  cam.sensor.max_incidence_deg = 85.0;
  const std::size_t kept = cam.render(s, 0).finite_count();
  CHECK(kept < all);
  CHECK(kept > 0);
  DepthCamera holes = DepthCamera{}.ideal();
  holes.sensor.hole_rate = 0.2;
  const double share =
      1.0 - static_cast<double>(holes.render(wall_at(2.0), 3).finite_count()) / (640.0 * 480.0);
  CHECK(share == Approx(0.2).margin(0.01));
}

TEST_CASE("the same scene and seed give the same frame", "[synth]") {
  const auto seq = make_sequence("static", {.frames = 2});
  const DepthCamera cam;
  const DepthFrame a = cam.render(seq.frames[0].scene, 5);
  const DepthFrame b = cam.render(seq.frames[0].scene, 5);
  const DepthFrame c = cam.render(seq.frames[0].scene, 6);
  std::size_t same = 0, differ = 0;
  for (std::size_t i = 0; i < a.points.size(); ++i) {
    const bool fa = a.points[i].allFinite();
    REQUIRE(fa == b.points[i].allFinite());
    if (fa)
      REQUIRE(a.points[i] == b.points[i]);
    if (fa && c.points[i].allFinite())
      (a.points[i] == c.points[i] ? same : differ) += 1;
  }
  CHECK(a.labels == b.labels);
  CHECK(differ > (same + differ) / 5);  // another seed, other noise (quantised: many agree)
}
