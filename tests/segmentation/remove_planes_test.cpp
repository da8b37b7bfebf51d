// SPDX-License-Identifier: BSD-3-Clause
#include <algorithm>
#include <numbers>
#include <vector>

#include <handpose/segmentation.hpp>
#include <support/catch.hpp>
#include <support/scenes.hpp>

using handpose::remove_planes;
using handpose::RemovePlanesParams;
using handpose::Status;
namespace ht = handpose::test;

namespace {

// The VGA scene at QVGA (320 x 240): a wall at 2 m, a table, a hand and arm at 1.8 m.
const ht::Scene& scene() {
  static const ht::Scene s =
      ht::render(ht::vga_scene_parts(), 21, {},
                 {.width = 320, .height = 240, .fx = 287.9, .fy = 287.9, .cx = 159.5, .cy = 119.5});
  return s;
}

double share_remaining(const std::vector<std::uint32_t>& remaining, ht::Part part) {
  const auto& s = scene();
  std::size_t total = 0, left = 0;
  std::vector<std::uint8_t> in(s.points.size(), 0);
  for (const auto i : remaining)
    in[i] = 1;
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    if (s.parts[i] == part) {
      ++total;
      left += in[i];
    }
  }
  REQUIRE(total > 0);
  return static_cast<double>(left) / static_cast<double>(total);
}

}  // namespace

TEST_CASE("remove_planes peels off the wall and the table and keeps the hand", "[segmentation]") {
  const auto& s = scene();
  const auto r = remove_planes(s.points, {.ransac = {.distance_threshold = 0.025}});
  REQUIRE(r.ok());
  REQUIRE(r.planes.size() == 2);
  CHECK(share_remaining(r.remaining, ht::Part::wall) < 0.01);
  CHECK(share_remaining(r.remaining, ht::Part::table) < 0.01);
  CHECK(share_remaining(r.remaining, ht::Part::hand) > 0.99);
  CHECK(share_remaining(r.remaining, ht::Part::arm) > 0.99);
  // The wall first (the larger), then the table (its normal along y).
  CHECK(std::abs(r.planes[0].plane[2]) > 0.95);
  CHECK(std::abs(r.planes[1].plane[1]) > 0.99);
  // remaining: ascending, finite, disjoint from every removed plane's inliers.
  CHECK(std::is_sorted(r.remaining.begin(), r.remaining.end()));
  std::vector<std::uint8_t> mark(s.points.size(), 0);
  for (const auto& p : r.planes) {
    for (const auto i : p.inliers) {
      CHECK(mark[i] == 0);
      mark[i] = 1;
    }
  }
  std::size_t finite = 0;
  for (const auto& p : s.points)
    finite += handpose::is_finite_point(p) ? 1 : 0;
  for (const auto i : r.remaining) {
    REQUIRE(mark[i] == 0);
    REQUIRE(handpose::is_finite_point(s.points[i]));
  }
  CHECK(r.remaining.size() + r.planes[0].inliers.size() + r.planes[1].inliers.size() == finite);
  CHECK(r.skipped_nonfinite == s.points.size() - finite);
}

TEST_CASE("remove_planes stops when a plane is too small", "[segmentation]") {
  const auto& s = scene();
  // The table holds about a fifth of the frame: with min_share 0.3 only the wall goes.
  const auto r = remove_planes(
      s.points, {.ransac = {.distance_threshold = 0.025}, .max_planes = 3, .min_share = 0.3});
  REQUIRE(r.planes.size() == 1);
  CHECK(share_remaining(r.remaining, ht::Part::table) > 0.99);
  const auto none = remove_planes(s.points, {.max_planes = 0});
  std::size_t finite = 0;
  for (const auto& p : s.points)
    finite += handpose::is_finite_point(p) ? 1 : 0;
  CHECK(none.planes.empty());
  CHECK(none.remaining.size() == finite);
  // The first plane is fitted but too small: every finite point remains, in input order.
  const auto big = remove_planes(s.points, {.min_inliers = s.points.size()});
  CHECK(big.planes.empty());
  CHECK(big.ok());
  CHECK(big.remaining == none.remaining);
  CHECK(big.skipped_nonfinite == s.points.size() - finite);
}

TEST_CASE("remove_planes: the first plane is fit_plane_ransac's on the cloud; threads",
          "[segmentation][threads]") {
  // The whole-cloud path fits its first plane on the cloud itself (its collect pass finds the
  // finite points off it): the same plane and inliers as fit_plane_ransac with the seed of
  // plane 0, and every thread count gives the same removal, whole cloud and index subset.
  const auto& s = scene();
  RemovePlanesParams p{.ransac = {.distance_threshold = 0.025, .seed = 7}};
  const auto one = remove_planes(s.points, p);
  REQUIRE(one.planes.size() == 2);
  handpose::PlaneRansacParams first = p.ransac;
  first.seed = handpose::splitmix64(p.ransac.seed);
  const auto direct = handpose::fit_plane_ransac(s.points, first);
  CHECK(one.planes[0].plane == direct.plane);
  CHECK(one.planes[0].inliers == direct.inliers);
  std::vector<std::uint32_t> idx;
  for (std::uint32_t i = 0; i < s.points.size(); i += 2)
    idx.push_back(i);
  const auto one_sub = remove_planes(s.points, idx, p);
  for (const int threads : {2, 3}) {
    p.ransac.num_threads = threads;
    const auto many = remove_planes(s.points, p);
    CHECK(many.remaining == one.remaining);
    REQUIRE(many.planes.size() == one.planes.size());
    for (std::size_t k = 0; k < many.planes.size(); ++k) {
      CHECK(many.planes[k].plane == one.planes[k].plane);
      CHECK(many.planes[k].inliers == one.planes[k].inliers);
    }
    CHECK(remove_planes(s.points, idx, p).remaining == one_sub.remaining);
  }
}

TEST_CASE("remove_planes keeps a plane narrower than min_extent (an open hand up close)",
          "[segmentation]") {
  // A wall at 2 m and a flat 16 x 16 cm patch of 8,000 points at 1.2 m: both planes of many
  // points; only the wall is wide.
  handpose::Rng rng(5);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 40000; ++i)
    pts.emplace_back(static_cast<float>(2.0 * rng.unit() - 1.0),
                     static_cast<float>(1.5 * rng.unit() - 0.75), 2.0f);
  for (int i = 0; i < 8000; ++i)
    pts.emplace_back(static_cast<float>(0.16 * rng.unit()), static_cast<float>(0.16 * rng.unit()),
                     1.2f);
  const RemovePlanesParams any{
      .ransac = {.distance_threshold = 0.01}, .min_inliers = 1000, .min_share = 0.01};
  CHECK(remove_planes(pts, any).planes.size() == 2);
  RemovePlanesParams wide = any;
  wide.min_extent = 0.4;
  const auto r = remove_planes(pts, wide);
  REQUIRE(r.planes.size() == 1);
  CHECK(r.planes[0].inliers.size() == 40000);
  CHECK(r.remaining.size() == 8000);
  wide.min_extent = -1.0;
  CHECK_THROWS_WITH(remove_planes(pts, wide), Contains("min_extent"));
}

TEST_CASE("remove_planes measures width across a strip at any angle (a forearm and flat hand)",
          "[segmentation]") {
  // A wall at 2 m, and a 90 x 12 cm flat strip at 1.1 m turned by 20, 35 and 60 degrees in its
  // plane: its bounding box in fixed axes is wide, but the strip is not.
  for (const double deg : {20.0, 35.0, 60.0}) {
    handpose::Rng rng(7);
    std::vector<Eigen::Vector3f> pts;
    for (int i = 0; i < 40000; ++i)
      pts.emplace_back(static_cast<float>(2.0 * rng.unit() - 1.0),
                       static_cast<float>(1.5 * rng.unit() - 0.75), 2.0f);
    const double a = deg * std::numbers::pi / 180.0;
    for (int i = 0; i < 9000; ++i) {
      const double along = 0.9 * rng.unit() - 0.45, across = 0.12 * rng.unit() - 0.06;
      pts.emplace_back(static_cast<float>(along * std::cos(a) - across * std::sin(a)),
                       static_cast<float>(along * std::sin(a) + across * std::cos(a)), 1.1f);
    }
    const auto r = remove_planes(pts, {.ransac = {.distance_threshold = 0.01},
                                       .min_inliers = 1000,
                                       .min_share = 0.01,
                                       .min_extent = 0.4});
    REQUIRE(r.planes.size() == 1);
    CHECK(r.planes[0].inliers.size() == 40000);
    CHECK(r.remaining.size() == 9000);
  }
}

TEST_CASE("remove_planes on an index subset keeps its order; bad input", "[segmentation]") {
  const auto& s = scene();
  std::vector<std::uint32_t> idx;
  for (std::uint32_t i = static_cast<std::uint32_t>(s.points.size()); i-- > 0;)
    idx.push_back(i);  // descending
  const auto r = remove_planes(s.points, idx, {.ransac = {.distance_threshold = 0.025}});
  REQUIRE(r.planes.size() == 2);
  CHECK(std::is_sorted(r.remaining.rbegin(), r.remaining.rend()));  // the input's order
  CHECK(share_remaining(r.remaining, ht::Part::hand) > 0.99);

  // `remaining` is exactly the finite input without the planes' inliers, in the input's order,
  // for the whole cloud and for ascending and descending index subsets alike.
  const auto expected = [&](const handpose::PlaneRemoval& removal,
                            const std::vector<std::uint32_t>& input) {
    std::vector<std::uint8_t> on_plane(s.points.size(), 0);
    for (const auto& plane : removal.planes) {
      for (const std::uint32_t i : plane.inliers)
        on_plane[i] = 1;
    }
    std::vector<std::uint32_t> out;
    for (const std::uint32_t i : input) {
      if (handpose::is_finite_point(s.points[i]) && on_plane[i] == 0)
        out.push_back(i);
    }
    return out;
  };
  CHECK(r.remaining == expected(r, idx));
  std::vector<std::uint32_t> ascending(idx.rbegin(), idx.rend());
  const auto whole = remove_planes(s.points, {.ransac = {.distance_threshold = 0.025}});
  REQUIRE(whole.planes.size() == 2);
  CHECK(whole.remaining == expected(whole, ascending));
  const auto sub = remove_planes(s.points, ascending, {.ransac = {.distance_threshold = 0.025}});
  CHECK(sub.remaining == expected(sub, ascending));

  const std::vector<Eigen::Vector3f> empty;
  CHECK(remove_planes(empty).status == Status::too_few_points);
  CHECK_THROWS_WITH(remove_planes(empty, {.max_planes = -1}), Contains("max_planes"));
  CHECK_THROWS_WITH(remove_planes(empty, {.min_share = 2.0}), Contains("min_share"));
  CHECK_THROWS_WITH(remove_planes(empty, {.ransac = {.distance_threshold = -1.0}}),
                    Contains("distance_threshold"));
  const std::vector<std::uint32_t> bad{1};
  CHECK_THROWS_WITH(remove_planes(empty, bad), Contains("out of range"));
}

TEST_CASE("a PlaneWorkspace reused frame after frame gives fresh results", "[segmentation]") {
  // The scene, then a smaller cloud, then an index subset, then the scene again: each call
  // must equal a call with buffers of its own; a bad call throws and leaves the last result.
  handpose::PlaneWorkspace ws;
  const auto& s = scene();
  const RemovePlanesParams p{.ransac = {.distance_threshold = 0.025}};
  const auto same = [](const handpose::PlaneRemoval& a, const handpose::PlaneRemoval& b) {
    if (a.remaining != b.remaining || a.planes.size() != b.planes.size() || a.status != b.status ||
        a.skipped_nonfinite != b.skipped_nonfinite)
      return false;
    for (std::size_t k = 0; k < a.planes.size(); ++k) {
      if (a.planes[k].plane != b.planes[k].plane || a.planes[k].inliers != b.planes[k].inliers)
        return false;
    }
    return true;
  };
  std::vector<Eigen::Vector3f> half(
      s.points.begin(), s.points.begin() + static_cast<std::ptrdiff_t>(s.points.size() / 2));
  std::vector<std::uint32_t> idx;
  for (std::uint32_t i = 0; i < s.points.size(); i += 3)
    idx.push_back(i);
  for (int round = 0; round < 2; ++round) {
    CHECK(same(remove_planes(s.points, p, ws), remove_planes(s.points, p)));
    CHECK(same(remove_planes(half, p, ws), remove_planes(half, p)));
    CHECK(same(remove_planes(s.points, idx, p, ws), remove_planes(s.points, idx, p)));
    const auto& last = remove_planes(s.points, p, ws);
    REQUIRE(last.planes.size() == 2);
    const auto kept = last.remaining;
    const std::vector<std::uint32_t> bad{0, static_cast<std::uint32_t>(s.points.size())};
    CHECK_THROWS_WITH(remove_planes(s.points, bad, p, ws), Contains("out of range"));
    RemovePlanesParams wrong = p;
    wrong.max_planes = -1;
    CHECK_THROWS_WITH(remove_planes(s.points, wrong, ws), Contains("max_planes"));
    CHECK(ws.result.remaining == kept);
  }
}

TEST_CASE("remove_planes: a wall's noisy margin is removed too and is not one of max_planes",
          "[segmentation]") {
  // Depth noise twice the usual (12 mm at 2 m) against a 15 mm threshold: a fifth of the wall
  // lies beyond the threshold, and with a smaller table (30 cm wide) RANSAC's second and
  // third planes are the wall again, 2 cm before and behind the first. They are removed as
  // its margins, and the table still counts as the second plane.
  auto parts = ht::vga_scene_parts();
  parts[1] = ht::plane_part(ht::Part::table, {0.0, 0.45, 1.4}, {0.0, -1.0, 0.0},
                            Eigen::Vector3d::UnitX(), 0.3, 0.6);
  const ht::Scene s =
      ht::render(parts, 21, {.depth_sigma_at_1m = 3e-3},
                 {.width = 320, .height = 240, .fx = 287.9, .fy = 287.9, .cx = 159.5, .cy = 119.5});
  const auto r = remove_planes(s.points, {.ransac = {.distance_threshold = 0.015}});
  REQUIRE(r.ok());
  REQUIRE(r.planes.size() == 4);
  for (int i = 1; i < 3; ++i) {  // the wall's margins
    CHECK(r.planes[i].plane.head<3>().dot(r.planes[0].plane.head<3>()) > 0.99);
    CHECK(std::abs(r.planes[i].plane[3] - r.planes[0].plane[3]) < 0.03);
  }
  CHECK(std::abs(r.planes[3].plane[1]) > 0.99);  // the table
  const auto left = [&](ht::Part part) {
    std::size_t total = 0, kept = 0;
    std::vector<std::uint8_t> in(s.points.size(), 0);
    for (const auto i : r.remaining)
      in[i] = 1;
    for (std::size_t i = 0; i < s.points.size(); ++i) {
      total += s.parts[i] == part ? 1 : 0;
      kept += s.parts[i] == part ? in[i] : 0;
    }
    return static_cast<double>(kept) / static_cast<double>(total);
  };
  CHECK(left(ht::Part::wall) < 0.02);
  CHECK(left(ht::Part::table) < 0.05);
  CHECK(left(ht::Part::hand) > 0.9);
}
