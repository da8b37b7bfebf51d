// SPDX-License-Identifier: BSD-3-Clause
// The voxel grid behind ICP's correspondences (search/nn_grid.hpp): every answer it gives is
// the exact nearest point, for its SIMD scan and its AVX2 scan alike.
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

#include <handpose/search/nn_grid.hpp>
#include <support/catch.hpp>
#include <support/clouds.hpp>

using handpose::detail::NnGrid;

namespace {

// The smallest float squared distance, computed as the grid does, from q (grid-local) to the
// points; +inf for none.
float brute_min(const std::vector<Eigen::Vector3f>& pts, const Eigen::Vector3d& origin,
                const NnGrid::Query& q) {
  float best = std::numeric_limits<float>::infinity();
  for (const auto& p : pts) {
    const Eigen::Vector3d l = p.cast<double>() - origin;
    const float dx = static_cast<float>(l.x()) - q.x;
    const float dy = static_cast<float>(l.y()) - q.y;
    const float dz = static_cast<float>(l.z()) - q.z;
    best = std::min(best, dx * dx + dy * dy + dz * dz);
  }
  return best;
}

}  // namespace

TEST_CASE("NnGrid answers are the exact nearest point, with both scans", "[search]") {
  const auto seed = GENERATE(1u, 2u, 3u);
  const bool surface = GENERATE(true, false);
  handpose::Rng rng(seed);
  std::vector<Eigen::Vector3f> pts;
  if (surface) {
    pts = handpose::test::hand_surface(seed, 4000, 0.001);
  } else {
    const Eigen::Matrix3Xd m = handpose::test::random_points(rng, 3000, 0.1);
    for (Eigen::Index i = 0; i < m.cols(); ++i)
      pts.push_back(m.col(i).cast<float>());
  }
  for (std::size_t i = 5; i + 1 < pts.size(); i += 97)
    pts[i + 1] = pts[i];  // duplicates
  std::vector<std::uint32_t> ids(pts.size());
  std::iota(ids.begin(), ids.end(), 0u);
  // `wide` is rebuilt in place over memory that held a larger, different cloud first.
  const std::vector<Eigen::Vector3f> other = handpose::test::hand_surface(seed + 9, 9000, 0.003);
  std::vector<std::uint32_t> other_ids(other.size());
  std::iota(other_ids.begin(), other_ids.end(), 0u);
  NnGrid wide(other, other_ids, true);
  wide.build(pts, ids, true);
  const NnGrid base(pts, ids, false);
  const Eigen::Vector3d origin = wide.origin();
  int near_queries = 0;
  int near_found = 0;
  for (int k = 0; k < 3000; ++k) {
    // Queries near the points, off them, and far off; bounds tight, loose and absent.
    const std::size_t near = rng.below(pts.size());
    const double spread = k % 3 == 0 ? 0.002 : (k % 3 == 1 ? 0.02 : 0.3);
    const Eigen::Vector3d w =
        pts[near].cast<double>() + handpose::test::gaussian_vector(rng, spread);
    const NnGrid::Query q{static_cast<float>(w.x() - origin.x()),
                          static_cast<float>(w.y() - origin.y()),
                          static_cast<float>(w.z() - origin.z())};
    const float truth = brute_min(pts, origin, q);
    const int bound_kind = k % 4;
    const float bound = bound_kind == 0
                            ? std::numeric_limits<float>::infinity()
                            : truth * (bound_kind == 1 ? 1.0f : 1.5f + 3.0f * bound_kind);
    float d2_wide = bound;
    float d2_base = bound;
    NnGrid::Point p_wide{0, 0, 0, std::numeric_limits<std::uint32_t>::max()};
    NnGrid::Point p_base = p_wide;
    const auto o_wide = wide.nearest_within(q, d2_wide, p_wide);
    const auto o_base = base.nearest_within(q, d2_base, p_base);
    REQUIRE(o_wide == o_base);
    REQUIRE(d2_wide == d2_base);
    REQUIRE(p_wide.id == p_base.id);
    near_queries += k % 3 == 0 ? 1 : 0;
    if (o_wide != NnGrid::Outcome::found)
      continue;
    near_found += k % 3 == 0 ? 1 : 0;
    if (truth < bound) {
      // A point strictly inside the bound exists: the answer is the nearest one.
      REQUIRE(d2_wide == truth);
      REQUIRE(p_wide.id < pts.size());
      const Eigen::Vector3d l = pts[p_wide.id].cast<double>() - origin;
      REQUIRE(static_cast<float>(l.x()) == p_wide.x);
    } else {
      REQUIRE(d2_wide == bound);  // nothing strictly closer: the bound stays
      REQUIRE(p_wide.id == std::numeric_limits<std::uint32_t>::max());
    }
  }
  CHECK(near_found == near_queries);  // the grid, not the kd-tree, answers queries on the data
}
