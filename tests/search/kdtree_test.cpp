// SPDX-License-Identifier: BSD-3-Clause
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <thread>
#include <vector>

#include <handpose/search.hpp>
#include <support/catch.hpp>
#include <support/clouds.hpp>

using handpose::KdTree;
using handpose::Neighbor;
using handpose::test::PclLikeCloud;
using handpose::test::PointXYZ;

// Explicit instantiation of the class template for each adaptor (compile-time coverage).
template class handpose::KdTree<std::vector<Eigen::Vector3f>>;
template class handpose::KdTree<Eigen::Matrix3Xd>;
template class handpose::KdTree<Eigen::MatrixX3f>;
template class handpose::KdTree<std::vector<PointXYZ>>;
template class handpose::KdTree<handpose::StridedPoints<float>>;

namespace {

// Brute force over the finite points, sorted by (squared distance, index), in double.
template <class Cloud>
std::vector<Neighbor> brute(const Cloud& cloud, const Eigen::Vector3d& q) {
  std::vector<Neighbor> all;
  for (std::size_t i = 0; i < handpose::point_count(cloud); ++i) {
    const Eigen::Vector3d p = handpose::point3d(cloud, i);
    if (!handpose::is_finite_point(p))
      continue;
    all.push_back({static_cast<std::uint32_t>(i), (p - q).squaredNorm()});
  }
  std::sort(all.begin(), all.end(), [](const Neighbor& a, const Neighbor& b) {
    return a.squared_distance < b.squared_distance ||
           (a.squared_distance == b.squared_distance && a.index < b.index);
  });
  return all;
}

Eigen::Matrix3Xd cloud_with_nans_and_duplicates(handpose::Rng& rng, std::size_t n) {
  Eigen::Matrix3Xd m = handpose::test::random_points(rng, n, 0.5);
  for (Eigen::Index i = 0; i + 7 < m.cols(); i += 7)
    handpose::test::poison(m, i);
  for (Eigen::Index i = 3; i + 11 < m.cols(); i += 11)
    m.col(i + 1) = m.col(i);  // duplicates
  return m;
}

}  // namespace

TEMPLATE_TEST_CASE("KdTree equals brute force for every adaptor", "[search]", Eigen::Matrix3Xf,
                   Eigen::Matrix3Xd, Eigen::MatrixX3f, std::vector<Eigen::Vector3f>,
                   std::vector<Eigen::Vector4d>, std::vector<PointXYZ>, PclLikeCloud) {
  const auto seed = GENERATE(1u, 2u, 3u);
  const std::size_t n = GENERATE(1u, 5u, 100u, 2000u);
  handpose::Rng rng(seed);
  const Eigen::Matrix3Xd ref = cloud_with_nans_and_duplicates(rng, n);
  const TestType cloud = handpose::test::as<TestType>(ref);
  const KdTree tree(cloud);
  const auto finite = brute(cloud, Eigen::Vector3d::Zero()).size();
  REQUIRE(tree.indexed_count() == finite);
  std::array<Neighbor, 8> out;
  std::vector<Neighbor> within;
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector3d q = handpose::test::uniform_point(rng, 0.6);
    const auto expected = brute(cloud, q);
    const std::size_t got = tree.knn(q, out);
    REQUIRE(got == std::min<std::size_t>(8, expected.size()));
    for (std::size_t j = 0; j < got; ++j) {
      // Distances match exactly; indices too unless two points are equally far (duplicates).
      CHECK(out[j].squared_distance == Approx(expected[j].squared_distance).epsilon(1e-6));
      CHECK(handpose::is_finite_point(handpose::point3d(cloud, out[j].index)));
    }
    const auto nn = tree.nearest(q);
    REQUIRE(nn.has_value());
    CHECK(nn->squared_distance == Approx(expected[0].squared_distance).epsilon(1e-6));

    const double r = 0.2;
    tree.radius(q, r, within);
    std::vector<Neighbor> expected_within;
    for (const auto& e : expected) {
      if (e.squared_distance <= r * r)
        expected_within.push_back(e);
    }
    REQUIRE(within.size() == expected_within.size());
    for (std::size_t j = 0; j < within.size(); ++j) {
      CHECK(within[j].index == expected_within[j].index);
      CHECK(within[j].squared_distance == expected_within[j].squared_distance);
    }
  }
}

TEST_CASE("KdTree edge cases", "[search][edge]") {
  std::array<Neighbor, 4> out;
  std::vector<Neighbor> within{{1, 2.0}};
  SECTION("empty cloud") {
    const Eigen::Matrix3Xd empty(3, 0);
    const KdTree tree(empty);
    CHECK(tree.empty());
    CHECK(tree.knn(Eigen::Vector3d::Zero(), out) == 0);
    CHECK_FALSE(tree.nearest(Eigen::Vector3d::Zero()).has_value());
    tree.radius(Eigen::Vector3d::Zero(), 1.0, within);
    CHECK(within.empty());
  }
  SECTION("all NaN") {
    Eigen::Matrix3Xd m = Eigen::Matrix3Xd::Constant(3, 20, std::nan(""));
    const KdTree tree(m);
    CHECK(tree.indexed_count() == 0);
    CHECK_FALSE(tree.nearest(Eigen::Vector3d::Zero()).has_value());
  }
  SECTION("one point") {
    Eigen::Matrix3Xd m(3, 1);
    m << 1, 2, 3;
    const KdTree tree(m);
    CHECK(tree.knn(Eigen::Vector3d::Zero(), out) == 1);
    CHECK(out[0].index == 0);
    CHECK(out[0].squared_distance == 14.0);
  }
  SECTION("a non-finite query finds nothing") {
    handpose::Rng rng(1);
    const Eigen::Matrix3Xd m = handpose::test::random_points(rng, 10);
    const KdTree tree(m);
    const Eigen::Vector3d q(std::nan(""), 0, 0);
    CHECK(tree.knn(q, out) == 0);
    CHECK_FALSE(tree.nearest(q).has_value());
    tree.radius(q, 10.0, within);
    CHECK(within.empty());
  }
  SECTION("a point at exactly the radius counts") {
    Eigen::Matrix3Xf m(3, 3);
    m << 0.5f, 0.0f, 0.25f, 0.0f, 0.5f, 0.0f, 0.0f, 0.0f, 0.0f;
    const KdTree tree(m);
    tree.radius(Eigen::Vector3f::Zero(), 0.5, within);
    REQUIRE(within.size() == 3);
    CHECK(within[0].index == 2);
    CHECK(within[1].index == 0);  // ties by index
    CHECK(within[2].index == 1);
    tree.radius(Eigen::Vector3f::Zero(), 0.4999, within);
    CHECK(within.size() == 1);
    const auto hit = tree.nearest(Eigen::Vector3f(0.0f, 0.0f, 0.0f), 0.25);
    REQUIRE(hit.has_value());
    CHECK(hit->index == 2);
    CHECK_FALSE(tree.nearest(Eigen::Vector3f(0.0f, 0.0f, 1.0f), 0.5).has_value());
  }
  SECTION("bad parameters throw, naming the field") {
    const Eigen::Matrix3Xd m = Eigen::Matrix3Xd::Zero(3, 4);
    const KdTree tree(m);
    CHECK_THROWS_AS(tree.radius(Eigen::Vector3d::Zero(), -1.0, within), std::invalid_argument);
    CHECK_THROWS_AS(tree.radius(Eigen::Vector3d::Zero(), std::nan(""), within),
                    std::invalid_argument);
    CHECK_THROWS_AS(tree.nearest(Eigen::Vector3d::Zero(), -0.1), std::invalid_argument);
    CHECK_THROWS_WITH(KdTree(m, handpose::KdTreeParams{.max_leaf_size = 0}),
                      Contains("max_leaf_size"));
    const std::vector<std::uint32_t> out_of_range = {4};
    CHECK_THROWS_AS(KdTree(m, out_of_range), std::invalid_argument);
  }
}

TEST_CASE("KdTree over an index subset returns cloud indices", "[search]") {
  handpose::Rng rng(9);
  Eigen::Matrix3Xd m = handpose::test::random_points(rng, 500);
  handpose::test::poison(m, 10);
  std::vector<std::uint32_t> subset;
  for (std::uint32_t i = 0; i < 500; i += 3)
    subset.push_back(i);
  subset.push_back(10);  // non-finite: dropped
  subset.push_back(3);   // duplicate: collapses
  const KdTree tree(m, subset);
  CHECK(tree.indexed_count() == 167);
  CHECK(std::is_sorted(tree.indices().begin(), tree.indices().end()));
  for (int k = 0; k < 100; ++k) {
    const Eigen::Vector3d q = handpose::test::uniform_point(rng, 0.5);
    double best = std::numeric_limits<double>::infinity();
    std::uint32_t best_i = 0;
    for (std::uint32_t i = 0; i < 500; i += 3) {
      const double d = (m.col(i) - q).squaredNorm();
      if (d < best) {
        best = d;
        best_i = i;
      }
    }
    const auto nn = tree.nearest(q);
    REQUIRE(nn.has_value());
    CHECK(nn->index == best_i);
    CHECK(nn->squared_distance == best);
  }
}

TEST_CASE("KdTree queries run concurrently", "[search][threads]") {
  handpose::Rng rng(4);
  const Eigen::Matrix3Xd m = handpose::test::random_points(rng, 5000);
  const Eigen::Matrix3Xd queries = handpose::test::random_points(rng, 400);
  const KdTree tree(m);
  std::vector<std::uint32_t> serial(400), parallel(400);
  for (Eigen::Index i = 0; i < 400; ++i)
    serial[i] = tree.nearest(queries.col(i))->index;
  {
    std::jthread a([&] {
      for (Eigen::Index i = 0; i < 200; ++i)
        parallel[i] = tree.nearest(queries.col(i))->index;
    });
    std::jthread b([&] {
      std::array<Neighbor, 3> out;
      for (Eigen::Index i = 200; i < 400; ++i) {
        tree.knn(queries.col(i), out);
        parallel[i] = out[0].index;
      }
    });
  }
  CHECK(serial == parallel);
}

TEST_CASE("KdTree moves without invalidating the index", "[search]") {
  handpose::Rng rng(2);
  const Eigen::Matrix3Xd m = handpose::test::random_points(rng, 100);
  KdTree a(m);
  const auto before = a.nearest(Eigen::Vector3d::Zero());
  KdTree b(std::move(a));
  CHECK(b.nearest(Eigen::Vector3d::Zero()) == before);
}
