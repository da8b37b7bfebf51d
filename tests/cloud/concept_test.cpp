// SPDX-License-Identifier: BSD-3-Clause
#include <array>
#include <span>
#include <vector>

#include <handpose/cloud.hpp>
#include <support/catch.hpp>
#include <support/clouds.hpp>

using handpose::point_cloud;
using handpose::test::PclLikeCloud;
using handpose::test::PointXYZ;

namespace {
struct SoaCloud {
  std::vector<float> x, y, z;
};
struct MixedTypes {
  float x;
  double y;
  float z;
};
}  // namespace

template <>
struct handpose::CloudTraits<SoaCloud> {
  using scalar = float;
  static std::size_t size(const SoaCloud& c) { return c.x.size(); }
  static Eigen::Vector3f point(const SoaCloud& c, std::size_t i) {
    return {c.x[i], c.y[i], c.z[i]};
  }
};

// What adapts, and what does not.
static_assert(point_cloud<Eigen::Matrix3Xf>);
static_assert(point_cloud<Eigen::Matrix3Xd>);
static_assert(point_cloud<Eigen::MatrixX3f>);
static_assert(point_cloud<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>);
static_assert(point_cloud<Eigen::Map<const Eigen::Matrix3Xf>>);
static_assert(point_cloud<Eigen::Ref<const Eigen::Matrix3Xd>>);
static_assert(point_cloud<Eigen::Map<const Eigen::MatrixX3d>>);
static_assert(point_cloud<Eigen::Matrix3d>);  // three points (columns)
static_assert(point_cloud<std::vector<Eigen::Vector3f>>);
static_assert(point_cloud<std::vector<Eigen::Vector4d>>);
static_assert(point_cloud<std::span<const Eigen::Vector3d>>);
static_assert(point_cloud<std::vector<PointXYZ>>);
static_assert(point_cloud<std::array<PointXYZ, 4>>);
static_assert(point_cloud<PclLikeCloud>);
static_assert(point_cloud<handpose::StridedPoints<float>>);
static_assert(point_cloud<handpose::Organized<std::vector<Eigen::Vector3f>>>);
static_assert(handpose::organized_point_cloud<handpose::Organized<std::vector<Eigen::Vector3f>>>);
static_assert(!handpose::organized_point_cloud<std::vector<Eigen::Vector3f>>);
static_assert(point_cloud<handpose::Subset<Eigen::Matrix3Xd>>);
static_assert(point_cloud<SoaCloud>);
static_assert(!point_cloud<Eigen::MatrixXf>);  // 3xN or Nx3 would be a guess
static_assert(!point_cloud<Eigen::VectorXf>);
static_assert(!point_cloud<std::vector<float>>);
static_assert(!point_cloud<std::vector<MixedTypes>>);
static_assert(!point_cloud<std::vector<Eigen::Vector2f>>);
static_assert(!point_cloud<int>);
static_assert(std::is_same_v<handpose::scalar_of<std::vector<PointXYZ>>, float>);
static_assert(std::is_same_v<handpose::scalar_of<Eigen::MatrixX3d>, double>);

namespace {
template <class Cloud>
void check_same_points(const Cloud& cloud, const Eigen::Matrix3Xd& ref, double tol) {
  REQUIRE(handpose::point_count(cloud) == static_cast<std::size_t>(ref.cols()));
  for (Eigen::Index i = 0; i < ref.cols(); ++i) {
    const Eigen::Vector3d p = handpose::point3d(cloud, static_cast<std::size_t>(i));
    CHECK((p - ref.col(i)).norm() <= tol);
  }
}
}  // namespace

TEMPLATE_TEST_CASE("every adaptor reads the same points", "[cloud]", Eigen::Matrix3Xf,
                   Eigen::Matrix3Xd, Eigen::MatrixX3f, Eigen::MatrixX3d,
                   std::vector<Eigen::Vector3f>, std::vector<Eigen::Vector3d>,
                   std::vector<Eigen::Vector4f>, std::vector<Eigen::Vector4d>,
                   std::vector<PointXYZ>, PclLikeCloud) {
  handpose::Rng rng(5);
  const Eigen::Matrix3Xd ref = handpose::test::random_points(rng, 37);
  const TestType cloud = handpose::test::as<TestType>(ref);
  const double tol = std::is_same_v<handpose::scalar_of<TestType>, float> ? 1e-7 : 0.0;
  check_same_points(cloud, ref, tol);
}

TEST_CASE("Map, Ref, blocks and spans read without copying", "[cloud]") {
  handpose::Rng rng(6);
  const Eigen::Matrix3Xd ref = handpose::test::random_points(rng, 10);
  const Eigen::Map<const Eigen::Matrix3Xd> map(ref.data(), 3, ref.cols());
  check_same_points(map, ref, 0.0);
  const Eigen::Ref<const Eigen::Matrix3Xd> ref_view(ref);
  check_same_points(ref_view, ref, 0.0);
  const auto block = ref.leftCols(4);
  check_same_points(block, ref.leftCols(4), 0.0);
  // The point of a Map refers into the buffer: same address.
  CHECK(handpose::point_at(map, 3).data() == ref.data() + 9);
  std::vector<Eigen::Vector3d> v(ref.cols());
  for (Eigen::Index i = 0; i < ref.cols(); ++i)
    v[static_cast<std::size_t>(i)] = ref.col(i);
  const std::span<const Eigen::Vector3d> span(v);
  check_same_points(span, ref, 0.0);
  CHECK(handpose::point_at(v, 2).data() == v[2].data());
}

TEST_CASE("StridedPoints reads xyz out of padded buffers", "[cloud]") {
  const std::vector<float> buf = {1, 2, 3, 99, 4, 5, 6, 99, 7, 8, 9, 99};
  const handpose::StridedPoints<float> view{buf.data(), 3, 4};
  Eigen::Matrix3Xd ref(3, 3);
  ref << 1, 4, 7, 2, 5, 8, 3, 6, 9;
  check_same_points(view, ref, 0.0);
  const std::vector<double> packed = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  check_same_points(handpose::StridedPoints<double>{packed.data(), 3, 3}, ref, 0.0);
}

TEST_CASE("a user type adapts with a CloudTraits specialisation", "[cloud]") {
  const SoaCloud c{{1, 2}, {3, 4}, {5, 6}};
  Eigen::Matrix3Xd ref(3, 2);
  ref << 1, 2, 3, 4, 5, 6;
  check_same_points(c, ref, 0.0);
}

TEST_CASE("organised and subset views", "[cloud]") {
  std::vector<Eigen::Vector3f> grid(6);
  for (std::size_t i = 0; i < 6; ++i)
    grid[i] = Eigen::Vector3f::Constant(static_cast<float>(i));
  const auto org = handpose::organized(grid, 3, 2);
  CHECK(handpose::cloud_width(org) == 3);
  CHECK(handpose::cloud_height(org) == 2);
  CHECK(handpose::point_count(org) == 6);
  CHECK(handpose::point3d(org, 4).x() == 4.0);
  CHECK_THROWS_AS(handpose::organized(grid, 4, 2), std::invalid_argument);

  const std::vector<std::uint32_t> idx = {5, 1, 1};
  const auto sub = handpose::subset(grid, idx);
  REQUIRE(handpose::point_count(sub) == 3);
  CHECK(handpose::point3d(sub, 0).x() == 5.0);
  CHECK(handpose::point3d(sub, 2).x() == 1.0);
  const std::vector<std::uint32_t> bad = {6};
  CHECK_THROWS_AS(handpose::subset(grid, bad), std::invalid_argument);
}
