// SPDX-License-Identifier: BSD-3-Clause
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

#include <handpose/segmentation.hpp>
#include <support/catch.hpp>
#include <support/clouds.hpp>
#include <support/data.hpp>
#include <support/pcd.hpp>
#include <support/scenes.hpp>

using handpose::fit_plane_ransac;
using handpose::PlaneFit;
using handpose::PlaneRansacParams;
using handpose::Status;
namespace ht = handpose::test;

namespace {

constexpr double pi = 3.14159265358979323846;
const float nan_f = std::numeric_limits<float>::quiet_NaN();

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(std::abs(a.normalized().dot(b.normalized())), 0.0, 1.0)) * 180.0 / pi;
}

// A plane patch with Gaussian noise along its normal, plus uniform outliers in a box.
struct PlaneScene {
  std::vector<Eigen::Vector3f> points;
  Eigen::Vector3d normal;
  double d = 0.0;  // normal . p + d = 0
  std::size_t on_plane = 0;
};

PlaneScene noisy_plane(std::uint64_t seed, std::size_t inliers, std::size_t outliers,
                       double sigma) {
  handpose::Rng rng(seed);
  PlaneScene s;
  s.normal = rng.unit_vector();
  const Eigen::Vector3d centre(0.2, -0.1, 1.5);
  s.d = -s.normal.dot(centre);
  const Eigen::Vector3d u = s.normal.unitOrthogonal();
  const Eigen::Vector3d v = s.normal.cross(u);
  for (std::size_t i = 0; i < inliers; ++i) {
    const Eigen::Vector3d p =
        centre + (rng.unit() - 0.5) * u + (rng.unit() - 0.5) * v + sigma * rng.normal() * s.normal;
    s.points.push_back(p.cast<float>());
  }
  for (std::size_t i = 0; i < outliers; ++i)
    s.points.push_back((centre + ht::uniform_point(rng, 0.5)).cast<float>());
  s.on_plane = inliers;
  return s;
}

// Checks what every PlaneFit promises: a unit normal, d >= 0, ascending unique inliers that
// are exactly the finite points within the threshold.
template <class Cloud>
void check_invariants(const Cloud& cloud, const PlaneFit& fit, double thr) {
  REQUIRE(fit.ok());
  CHECK(fit.plane.head<3>().norm() == Approx(1.0).margin(1e-12));
  CHECK(fit.plane[3] >= 0.0);
  CHECK(std::is_sorted(fit.inliers.begin(), fit.inliers.end()));
  CHECK(std::adjacent_find(fit.inliers.begin(), fit.inliers.end()) == fit.inliers.end());
  std::vector<std::uint8_t> in(handpose::point_count(cloud), 0);
  for (const auto i : fit.inliers)
    in[i] = 1;
  std::size_t wrong = 0;
  for (std::size_t i = 0; i < in.size(); ++i) {
    const Eigen::Vector3d p = handpose::point3d(cloud, i);
    if (!handpose::is_finite_point(p)) {
      wrong += in[i];
      continue;
    }
    const double dist = std::abs(fit.signed_distance(p));
    if (in[i] != 0 && dist > thr * (1 + 1e-9))
      ++wrong;
    if (in[i] == 0 && dist < thr * (1 - 1e-9))
      ++wrong;
  }
  CHECK(wrong == 0);
}

}  // namespace

TEST_CASE("fit_plane_ransac recovers a plane under noise and 50% outliers", "[segmentation]") {
  const auto seed = GENERATE(1u, 2u, 3u, 4u);
  const auto s = noisy_plane(seed, 5000, 5000, 0.003);
  const double thr = 0.01;
  const auto fit = fit_plane_ransac(s.points, {.distance_threshold = thr, .seed = seed});
  check_invariants(s.points, fit, thr);
  CHECK(angle_deg(fit.plane.head<3>(), s.normal) < 0.3);
  // The same plane: a point on the true plane is on the fitted one within 1 mm.
  const Eigen::Vector3d on = -s.d * s.normal;
  CHECK(std::abs(fit.signed_distance(on)) < 1e-3);
  // Its consensus is the true plane's consensus (the inliers plus outliers that happen to be
  // within the threshold), within 1%.
  std::size_t truth = 0;
  for (const auto& p : s.points)
    truth += std::abs(s.normal.dot(p.cast<double>()) + s.d) <= thr ? 1 : 0;
  CHECK(std::abs(static_cast<double>(fit.inliers.size()) - static_cast<double>(truth)) <
        0.01 * static_cast<double>(truth));
  CHECK(fit.rms_distance > 0.0);
  CHECK(fit.rms_distance < thr);
  CHECK(fit.iterations < 1000);  // the adaptive stop fired (w is about 0.5: k is about 35)
  CHECK(fit.skipped_nonfinite == 0);
}

TEST_CASE("fit_plane_ransac: seeds and threads", "[segmentation][threads]") {
  const auto s = noisy_plane(9, 20000, 20000, 0.004);
  const PlaneRansacParams base{.distance_threshold = 0.01, .seed = 5};
  const auto one = fit_plane_ransac(s.points, base);
  for (const int threads : {2, 3, 0}) {
    PlaneRansacParams p = base;
    p.num_threads = threads;
    const auto other = fit_plane_ransac(s.points, p);
    CHECK(other.plane == one.plane);  // bit for bit
    CHECK(other.inliers == one.inliers);
    CHECK(other.iterations == one.iterations);
  }
  // Scoring every hypothesis on every point of a large cloud: batches big enough to be
  // scored on several threads (small ones stay on the calling thread).
  const auto big = noisy_plane(10, 80000, 80000, 0.004);
  PlaneRansacParams all = base;
  all.scoring_points = 0;
  const auto big_one = fit_plane_ransac(big.points, all);
  for (const int threads : {2, 3}) {
    PlaneRansacParams p = all;
    p.num_threads = threads;
    const auto other = fit_plane_ransac(big.points, p);
    CHECK(other.plane == big_one.plane);
    CHECK(other.inliers == big_one.inliers);
    CHECK(other.iterations == big_one.iterations);
  }
  const auto again = fit_plane_ransac(s.points, base);
  CHECK(again.plane == one.plane);
  PlaneRansacParams other_seed = base;
  other_seed.seed = 6;
  const auto reseeded = fit_plane_ransac(s.points, other_seed);
  CHECK(angle_deg(reseeded.plane.head<3>(), one.plane.head<3>()) < 0.3);  // same plane, found anew
}

TEST_CASE("fit_plane_ransac: iterations, confidence and scoring on every point", "[segmentation]") {
  const auto s = noisy_plane(4, 3000, 3000, 0.003);
  const auto all = fit_plane_ransac(
      s.points, {.distance_threshold = 0.01, .max_iterations = 200, .confidence = 1.0});
  CHECK(all.iterations == 200);  // confidence 1: every sample drawn
  check_invariants(s.points, all, 0.01);
  const auto capped = fit_plane_ransac(s.points, {.distance_threshold = 0.01, .max_iterations = 7});
  CHECK(capped.iterations <= 7);
  const auto exhaustive =
      fit_plane_ransac(s.points, {.distance_threshold = 0.01, .scoring_points = 0});
  check_invariants(s.points, exhaustive, 0.01);
  CHECK(angle_deg(exhaustive.plane.head<3>(), s.normal) < 0.3);
  const auto raw = fit_plane_ransac(s.points, {.distance_threshold = 0.01, .refinements = 0});
  check_invariants(s.points, raw, 0.01);  // the minimal-sample plane, inliers still exact
}

TEST_CASE("fit_plane_ransac: holes, double clouds, organised clouds and index subsets",
          "[segmentation]") {
  auto s = noisy_plane(6, 4000, 1000, 0.002);
  for (std::size_t i = 0; i < s.points.size(); i += 3)
    s.points[i] = Eigen::Vector3f(nan_f, 0.0f, 0.0f);
  s.points[1] = Eigen::Vector3f(std::numeric_limits<float>::infinity(), 0.0f, 0.0f);
  const std::size_t holes = (s.points.size() + 2) / 3 + 1;
  const auto fit = fit_plane_ransac(s.points, {.distance_threshold = 0.01});
  check_invariants(s.points, fit, 0.01);
  CHECK(fit.skipped_nonfinite == holes);
  CHECK(angle_deg(fit.plane.head<3>(), s.normal) < 0.3);

  // The same in double, in a 3xN matrix: the same plane.
  Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(s.points.size()));
  for (std::size_t i = 0; i < s.points.size(); ++i)
    m.col(static_cast<Eigen::Index>(i)) = s.points[i].cast<double>();
  const auto fd = fit_plane_ransac(m, {.distance_threshold = 0.01});
  check_invariants(m, fd, 0.01);
  CHECK(angle_deg(fd.plane.head<3>(), fit.plane.head<3>()) < 0.05);

  // Organised: 100 x 50 with its holes, as a depth image.
  const auto org = handpose::organized(s.points, 100, 50);
  const auto fo = fit_plane_ransac(org, {.distance_threshold = 0.01});
  CHECK(fo.inliers == fit.inliers);
  const auto mask = handpose::index_mask(fo.inliers, s.points.size());
  CHECK(std::accumulate(mask.begin(), mask.end(), std::size_t{0}) == fo.inliers.size());

  // An index subset (the odd points, given in descending order): cloud indices come back,
  // ascending, all of them in the subset.
  std::vector<std::uint32_t> odd;
  for (std::uint32_t i = static_cast<std::uint32_t>(s.points.size()); i-- > 0;) {
    if (i % 2 == 1)
      odd.push_back(i);
  }
  const auto fs = fit_plane_ransac(s.points, odd, {.distance_threshold = 0.01});
  REQUIRE(fs.ok());
  CHECK(std::is_sorted(fs.inliers.begin(), fs.inliers.end()));
  CHECK(std::all_of(fs.inliers.begin(), fs.inliers.end(), [](std::uint32_t i) { return i % 2; }));
  std::size_t expected = 0;
  for (const auto i : odd) {
    const Eigen::Vector3d p = s.points[i].cast<double>();
    expected += handpose::is_finite_point(p) && std::abs(fs.signed_distance(p)) <= 0.01 ? 1 : 0;
  }
  CHECK(fs.inliers.size() == expected);
  CHECK(fs.skipped_nonfinite > 0);
}

TEST_CASE("fit_plane_ransac: at the threshold, 1e-9 of it decides (float cannot, double does)",
          "[segmentation]") {
  // A double cloud on the plane z = 0.5 (a 100 x 100 grid), and 2 x 300 pairs of points off it
  // at thr (1 - 1e-9) or thr (1 + 1e-9), one above and one below. The plane is the minimal
  // sample's (no refit: a least-squares plane could tilt to take in more of the points at the
  // boundary), three grid points: z = 0.5 exactly. The two sets are 3e-11 m apart, less than
  // float resolves (a distance of 0.015 to 1e-9 m), so the collect pass hands them to double;
  // deciding them in float fails this test.
  const double thr = 0.015;
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 100; ++i) {
    for (int j = 0; j < 100; ++j)
      pts.emplace_back(-0.5 + 0.01 * i, -0.5 + 0.01 * j, 0.5);
  }
  std::vector<std::uint8_t> expect(pts.size(), 1);
  handpose::Rng rng(3);
  for (const double f : {1.0 - 1e-9, 1.0 + 1e-9}) {
    for (int k = 0; k < 300; ++k) {
      const double x = rng.unit() - 0.5, y = rng.unit() - 0.5;
      for (const double side : {1.0, -1.0}) {
        pts.emplace_back(x, y, 0.5 + side * f * thr);
        expect.push_back(f < 1.0 ? 1 : 0);
      }
    }
  }
  const auto fit = fit_plane_ransac(pts, {.distance_threshold = thr, .refinements = 0});
  REQUIRE(fit.ok());
  REQUIRE(std::abs(fit.plane.z()) == Approx(1.0).epsilon(0).margin(1e-12));
  REQUIRE(fit.plane.w() == Approx(0.5).epsilon(0).margin(1e-12));
  std::vector<std::uint8_t> got(pts.size(), 0);
  for (const auto i : fit.inliers)
    got[i] = 1;
  CHECK(fit.inliers.size() == 10000 + 600);
  CHECK(got == expect);
  CHECK(fit.skipped_nonfinite == 0);
}

TEST_CASE("fit_plane_ransac: degenerate and too few points", "[segmentation]") {
  SECTION("empty") {
    const std::vector<Eigen::Vector3f> none;
    const auto f = fit_plane_ransac(none);
    CHECK(f.status == Status::too_few_points);
    CHECK(f.inliers.empty());
  }
  SECTION("two finite points among holes") {
    std::vector<Eigen::Vector3f> c(50, Eigen::Vector3f(nan_f, nan_f, nan_f));
    c[10] = {0.0f, 0.0f, 1.0f};
    c[40] = {1.0f, 0.0f, 1.0f};
    const auto f = fit_plane_ransac(c);
    CHECK(f.status == Status::too_few_points);
    CHECK(f.skipped_nonfinite == 48);
  }
  SECTION("all on one line") {
    std::vector<Eigen::Vector3f> line;
    for (int i = 0; i < 500; ++i)
      line.emplace_back(0.01f * static_cast<float>(i), 0.02f * static_cast<float>(i), 1.0f);
    line.emplace_back(nan_f, 0.0f, 0.0f);
    const auto f = fit_plane_ransac(line);
    CHECK(f.status == Status::degenerate);
    CHECK(f.inliers.empty());
    CHECK(f.iterations == 1000);
  }
  SECTION("all coincident") {
    const std::vector<Eigen::Vector3f> same(100, Eigen::Vector3f(0.5f, 0.5f, 2.0f));
    CHECK(fit_plane_ransac(same).status == Status::degenerate);
  }
  SECTION("exactly three points") {
    const std::vector<Eigen::Vector3f> three{{0, 0, 1}, {1, 0, 1}, {0, 1, 1}};
    const auto f = fit_plane_ransac(three, {.distance_threshold = 1e-6});
    REQUIRE(f.ok());
    CHECK(f.inliers.size() == 3);
    CHECK(angle_deg(f.plane.head<3>(), Eigen::Vector3d::UnitZ()) < 1e-6);
    CHECK(f.plane[3] == Approx(1.0).epsilon(1e-9));  // z = 1, n = -z: n.p + 1 = 0
  }
}

TEST_CASE("fit_plane_ransac: parameters out of their domain throw, naming the field",
          "[segmentation]") {
  const std::vector<Eigen::Vector3f> c{{0, 0, 1}, {1, 0, 1}, {0, 1, 1}};
  const auto throws_with = [&](PlaneRansacParams p, const char* field) {
    CHECK_THROWS_WITH(fit_plane_ransac(c, p), Contains(field));
  };
  throws_with({.distance_threshold = 0.0}, "distance_threshold");
  throws_with({.distance_threshold = std::numeric_limits<double>::infinity()},
              "distance_threshold");
  throws_with({.max_iterations = 0}, "max_iterations");
  throws_with({.confidence = 0.0}, "confidence");
  throws_with({.confidence = 1.5}, "confidence");
  throws_with({.num_threads = -1}, "num_threads");
  throws_with({.verify_candidates = 0}, "verify_candidates");
  throws_with({.refinements = -1}, "refinements");
  const std::vector<std::uint32_t> bad{0, 7};
  CHECK_THROWS_WITH(fit_plane_ransac(c, bad), Contains("out of range"));
}

TEST_CASE("fit_plane_ransac: the threshold on a hand 20 cm in front of a wall (paper Fig. 3)",
          "[segmentation]") {
  // A wall at 1 m, a hand (a ball of a palm) 20 cm in front of it, an arm reaching back to
  // 5 cm from the wall; depth noise of 1 cm.
  const std::vector<ht::Primitive> parts{
      ht::plane_part(ht::Part::wall, {0.0, 0.0, 1.0}, {0.0, 0.0, -1.0}),
      ht::sphere_part(ht::Part::hand, {0.0, 0.0, 0.82}, 0.04),
      ht::capsule_part(ht::Part::arm, {0.02, 0.04, 0.83}, {0.2, 0.3, 0.92}, 0.03)};
  const ht::Camera cam{
      .width = 320, .height = 240, .fx = 287.9, .fy = 287.9, .cx = 159.5, .cy = 119.5};
  const auto scene = ht::render(parts, 3, {.depth_sigma_at_1m = 0.01}, cam);
  const auto removed_share = [&](const PlaneFit& f, ht::Part part) {
    const auto mask = handpose::index_mask(f.inliers, scene.points.size());
    std::size_t total = 0, removed = 0;
    for (std::size_t i = 0; i < mask.size(); ++i) {
      if (scene.parts[i] == part) {
        ++total;
        removed += mask[i];
      }
    }
    REQUIRE(total > 100);
    return static_cast<double>(removed) / static_cast<double>(total);
  };
  const auto fit = [&](double thr) {
    return fit_plane_ransac(scene.points, {.distance_threshold = thr});
  };
  const auto f16 = fit(0.16), f10 = fit(0.10), f01 = fit(0.01);
  // 0.01: the wall's noise exceeds the threshold and much of it stays.
  CHECK(removed_share(f01, ht::Part::wall) < 0.8);
  // 0.10 and 0.16 clear the wall and keep the hand...
  CHECK(removed_share(f10, ht::Part::wall) > 0.999);
  CHECK(removed_share(f16, ht::Part::wall) > 0.999);
  CHECK(removed_share(f10, ht::Part::hand) < 0.01);
  CHECK(removed_share(f16, ht::Part::hand) < 0.01);
  // ... but 0.16 eats more of the arm where it nears the wall.
  CHECK(removed_share(f16, ht::Part::arm) > removed_share(f10, ht::Part::arm) + 0.1);
  CHECK(removed_share(f10, ht::Part::arm) > removed_share(f01, ht::Part::arm));
}

TEST_CASE("fit_plane_ransac on a VGA Kinect-like frame: the wall, to 0.15 deg", "[segmentation]") {
  const auto scene = ht::render(ht::vga_scene_parts(), 11);
  const double a = 10.0 * pi / 180.0;
  const Eigen::Vector3d wall_n(std::sin(a), 0.0, -std::cos(a));
  const double wall_d = -wall_n.dot(Eigen::Vector3d(0.0, 0.0, 2.0));
  const double thr = 0.01;
  const auto fit = fit_plane_ransac(scene.points, {.distance_threshold = thr});
  check_invariants(scene.points, fit, thr);
  CHECK(angle_deg(fit.plane.head<3>(), wall_n) < 0.15);
  std::size_t truth = 0;
  for (const auto& p : scene.points) {
    truth += handpose::is_finite_point(p) && std::abs(wall_n.dot(p.cast<double>()) + wall_d) <= thr
                 ? 1
                 : 0;
  }
  CHECK(std::abs(static_cast<double>(fit.inliers.size()) - static_cast<double>(truth)) <
        0.01 * static_cast<double>(truth));
}

TEST_CASE("fit_plane_ransac reproduces PCL's plane test on real data", "[segmentation][real]") {
  // PCL test/sample_consensus/test_sample_consensus_plane_models.cpp: RANSAC, threshold 0.03,
  // more than 2000 inliers, coefficients / d close to (-0.8964, -0.5868, -1.208) (0.1).
  const auto pcd = ht::read_pcd(ht::real_data("pcl_test/sac_plane_test.pcd"));
  REQUIRE(pcd.points.size() == 3283);
  for (const std::uint64_t seed : {0u, 1u, 2u}) {
    const auto fit = fit_plane_ransac(pcd.points, {.distance_threshold = 0.03, .seed = seed});
    check_invariants(pcd.points, fit, 0.03);
    CHECK(fit.inliers.size() > 2000);
    const Eigen::Vector3d r = fit.plane.head<3>() / fit.plane[3];
    CHECK(r.x() == Approx(-0.8964).margin(0.1));
    CHECK(r.y() == Approx(-0.5868).margin(0.1));
    CHECK(r.z() == Approx(-1.208).margin(0.1));
    // The inliers projected onto the refined plane, as PCL's test checks them (1e-3).
    const auto project = [&](std::size_t k) {
      const Eigen::Vector3d p = pcd.points[fit.inliers[k]].cast<double>();
      return Eigen::Vector3d(p - fit.signed_distance(p) * fit.plane.head<3>());
    };
    CHECK((project(20) - Eigen::Vector3d(1.1266, 0.0152, -0.0156)).cwiseAbs().maxCoeff() < 1e-3);
    CHECK((project(30) - Eigen::Vector3d(1.1843, -0.0635, -0.0201)).cwiseAbs().maxCoeff() < 1e-3);
    CHECK((project(50) - Eigen::Vector3d(1.0749, -0.0586, 0.0587)).cwiseAbs().maxCoeff() < 1e-3);
  }
}

TEST_CASE(
    "fit_plane_ransac with a workspace: the same fits call after call, and bad input "
    "changes nothing",
    "[segmentation]") {
  const auto same_fit = [](const PlaneFit& a, const PlaneFit& b) {
    CHECK(a.status == b.status);
    CHECK(a.plane == b.plane);
    CHECK(a.inliers == b.inliers);
    CHECK(a.iterations == b.iterations);
    CHECK(a.rms_distance == b.rms_distance);
    CHECK(a.skipped_nonfinite == b.skipped_nonfinite);
  };
  handpose::PlaneRansacWorkspace ws;
  const auto large = noisy_plane(1, 40000, 20000, 0.003);
  auto holes = noisy_plane(2, 3000, 3000, 0.003).points;
  for (std::size_t i = 0; i < holes.size(); i += 3)
    holes[i] = Eigen::Vector3f(nan_f, nan_f, nan_f);
  std::vector<Eigen::Vector3f> line;
  for (int i = 0; i < 300; ++i)
    line.emplace_back(0.01f * static_cast<float>(i), 0.0f, 1.0f);
  std::vector<std::uint32_t> odd;
  for (std::uint32_t i = 1; i < large.points.size(); i += 2)
    odd.push_back(i);
  const PlaneRansacParams p{.distance_threshold = 0.01, .seed = 5};
  // Large, then smaller with holes, then degenerate, then a subset, then large again: each
  // fit on the grown buffers equals a fresh one, and nothing of the call before shows.
  same_fit(fit_plane_ransac(large.points, p, ws), fit_plane_ransac(large.points, p));
  same_fit(fit_plane_ransac(holes, p, ws), fit_plane_ransac(holes, p));
  same_fit(fit_plane_ransac(line, p, ws), fit_plane_ransac(line, p));
  CHECK(ws.result.status == Status::degenerate);
  CHECK(ws.result.inliers.empty());
  same_fit(fit_plane_ransac(large.points, odd, p, ws), fit_plane_ransac(large.points, odd, p));
  const PlaneFit before = fit_plane_ransac(large.points, p, ws);
  same_fit(before, fit_plane_ransac(large.points, p));
  // Invalid parameters and an index out of range throw before the workspace changes.
  CHECK_THROWS_WITH(fit_plane_ransac(holes, {.distance_threshold = -1.0}, ws),
                    Contains("distance_threshold"));
  const std::vector<std::uint32_t> bad{0, static_cast<std::uint32_t>(large.points.size())};
  CHECK_THROWS_WITH(fit_plane_ransac(large.points, bad, p, ws), Contains("out of range"));
  same_fit(ws.result, before);
}
