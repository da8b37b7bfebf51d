// SPDX-License-Identifier: BSD-3-Clause
#include <algorithm>
#include <cmath>
#include <limits>
#include <cstring>
#include <map>
#include <numeric>
#include <unordered_map>
#include <vector>

#include <handpose/segmentation.hpp>
#include <support/catch.hpp>
#include <support/clouds.hpp>
#include <support/data.hpp>
#include <support/pcd.hpp>

using handpose::cluster_dbscan;
using handpose::Clustering;
using handpose::DbscanParams;
using handpose::Status;
namespace ht = handpose::test;

namespace {

const float nan_f = std::numeric_limits<float>::quiet_NaN();

double d2(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  const double dx = static_cast<double>(a.x()) - b.x();
  const double dy = static_cast<double>(a.y()) - b.y();
  const double dz = static_cast<double>(a.z()) - b.z();
  return dx * dx + dy * dy + dz * dz;
}

// The definition, O(n^2): core flags, components of core points, border points to their
// nearest core point within eps (ties: the lower index), as cluster_dbscan documents.
struct Reference {
  std::vector<std::uint8_t> core;
  std::vector<std::int64_t> component;  // a core point's root; for a border point, that of
                                        // its nearest core point; -1 noise
};

Reference brute_dbscan(const std::vector<Eigen::Vector3f>& pts, double eps,
                       std::size_t min_points) {
  const std::size_t n = pts.size();
  const double e2 = eps * eps;
  Reference r;
  r.core.assign(n, 0);
  r.component.assign(n, -1);
  std::vector<std::size_t> parent(n);
  std::iota(parent.begin(), parent.end(), std::size_t{0});
  const auto find = [&](std::size_t a) {
    while (parent[a] != a)
      a = parent[a] = parent[parent[a]];
    return a;
  };
  for (std::size_t i = 0; i < n; ++i) {
    if (!pts[i].allFinite())
      continue;
    std::size_t c = 0;
    for (std::size_t j = 0; j < n; ++j)
      c += pts[j].allFinite() && d2(pts[i], pts[j]) <= e2 ? 1 : 0;
    r.core[i] = c >= min_points ? 1 : 0;
  }
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n && r.core[i]; ++j) {
      if (r.core[j] && d2(pts[i], pts[j]) <= e2)
        parent[find(i)] = find(j);
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (r.core[i]) {
      r.component[i] = static_cast<std::int64_t>(find(i));
      continue;
    }
    if (!pts[i].allFinite())
      continue;
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < n; ++j) {
      const double e = r.core[j] ? d2(pts[i], pts[j]) : best + 1.0;
      if (e <= e2 && e < best) {
        best = e;
        r.component[i] = static_cast<std::int64_t>(find(j));
      }
    }
  }
  return r;
}

// Labels equal to the reference partition: same noise, and a bijection between cluster ids
// and reference components.
void check_against(const std::vector<Eigen::Vector3f>& pts, const Clustering& c,
                   const Reference& ref) {
  REQUIRE(c.labels.size() == pts.size());
  std::map<std::int32_t, std::int64_t> to_ref;
  std::map<std::int64_t, std::int32_t> from_ref;
  std::size_t mismatches = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const std::int32_t l = c.labels[i];
    const std::int64_t r = ref.component[i];
    if ((l < 0) != (r < 0)) {
      ++mismatches;
      continue;
    }
    if (l < 0)
      continue;
    const auto [a, fresh_a] = to_ref.emplace(l, r);
    const auto [b, fresh_b] = from_ref.emplace(r, l);
    if (a->second != r || b->second != l)
      ++mismatches;
  }
  CHECK(mismatches == 0);
  CHECK(static_cast<std::size_t>(c.cluster_count) == from_ref.size());
}

// What every Clustering promises: ids by size descending, sizes and centroids consistent.
void check_clustering(const std::vector<Eigen::Vector3f>& pts, const Clustering& c) {
  std::vector<std::uint32_t> size(static_cast<std::size_t>(c.cluster_count), 0);
  std::vector<Eigen::Vector3d> sum(size.size(), Eigen::Vector3d::Zero());
  for (std::size_t i = 0; i < c.labels.size(); ++i) {
    const std::int32_t l = c.labels[i];
    REQUIRE(l >= -1);
    REQUIRE(l < c.cluster_count);
    if (l >= 0) {
      ++size[static_cast<std::size_t>(l)];
      sum[static_cast<std::size_t>(l)] += pts[i].cast<double>();
    }
  }
  CHECK(size == c.sizes);
  CHECK(std::is_sorted(size.rbegin(), size.rend()));
  for (std::size_t k = 0; k < size.size(); ++k) {
    REQUIRE(size[k] > 0);
    CHECK((sum[k] / size[k] - c.centroids[k]).norm() < 1e-9);
  }
}

}  // namespace

TEST_CASE("cluster_dbscan equals the definition on random clouds with noise", "[segmentation]") {
  const auto seed = GENERATE(1u, 2u, 3u, 4u, 5u, 6u);
  const auto min_points = GENERATE(std::size_t{4}, std::size_t{10});
  auto pts = ht::blobs(seed, 300, 4, 0.02, 400);
  for (std::size_t i = 0; i < pts.size(); i += 97)
    pts[i] = Eigen::Vector3f(nan_f, nan_f, nan_f);
  const double eps = 0.012;
  const auto c = cluster_dbscan(pts, {.eps = eps, .min_points = min_points});
  REQUIRE(c.ok());
  const auto ref = brute_dbscan(pts, eps, min_points);
  check_against(pts, c, ref);
  check_clustering(pts, c);
  CHECK(c.cluster_count >= 1);
  CHECK(c.skipped_nonfinite == (pts.size() + 96) / 97);
  // Every border point is labelled with the cluster of a core point within eps.
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (c.labels[i] < 0 || ref.core[i])
      continue;
    bool found = false;
    for (std::size_t j = 0; j < pts.size() && !found; ++j)
      found = ref.core[j] && c.labels[j] == c.labels[i] && d2(pts[i], pts[j]) <= eps * eps;
    CHECK(found);
  }
}

TEST_CASE("cluster_dbscan: min_points 1, duplicates, and eps on the boundary", "[segmentation]") {
  SECTION("min_points = 1: every point is core, clusters are components") {
    const auto pts = ht::blobs(7, 200, 3, 0.01, 300);
    const auto c = cluster_dbscan(pts, {.eps = 0.01, .min_points = 1});
    check_against(pts, c, brute_dbscan(pts, 0.01, 1));
    CHECK(std::none_of(c.labels.begin(), c.labels.end(), [](auto l) { return l < 0; }));
  }
  SECTION("duplicates count each") {
    std::vector<Eigen::Vector3f> pts(12, Eigen::Vector3f(0.1f, 0.2f, 0.3f));
    pts.emplace_back(0.5f, 0.5f, 0.5f);
    pts.resize(pts.size() + 4, Eigen::Vector3f(0.9f, 0.9f, 0.9f));
    const auto c = cluster_dbscan(pts, {.eps = 0.001, .min_points = 5});
    CHECK(c.cluster_count == 1);
    CHECK(c.sizes == std::vector<std::uint32_t>{12});
    CHECK(c.labels[12] == -1);
    CHECK(c.labels[13] == -1);  // 4 duplicates: not core
    const auto c4 = cluster_dbscan(pts, {.eps = 0.001, .min_points = 4});
    CHECK(c4.cluster_count == 2);
  }
  SECTION("a distance of exactly eps counts") {
    // A chain with steps of exactly 0.25 (exact in binary): linked at eps = 0.25 only.
    std::vector<Eigen::Vector3f> chain;
    for (int i = 0; i < 8; ++i)
      chain.emplace_back(0.25f * static_cast<float>(i), 1.0f, 2.0f);
    const auto at = cluster_dbscan(chain, {.eps = 0.25, .min_points = 2});
    CHECK(at.cluster_count == 1);
    CHECK(at.sizes[0] == 8);
    const auto below = cluster_dbscan(chain, {.eps = std::nextafter(0.25, 0.0), .min_points = 2});
    CHECK(below.cluster_count == 0);
    // min_points 3: the two ends have 2 neighbours (border points), the rest 3.
    const auto three = cluster_dbscan(chain, {.eps = 0.25, .min_points = 3});
    CHECK(three.cluster_count == 1);
    CHECK(three.labels.front() == 0);
    CHECK(three.labels.back() == 0);
  }
  SECTION("a border point between two clusters joins the nearer core point") {
    // Two rows of points reaching away from each other (x <= 0 and x >= 0.3), and a point
    // between them that sees only the nearest point of each: a border point of both.
    std::vector<Eigen::Vector3f> pts;
    for (int i = 0; i < 6; ++i) {
      pts.emplace_back(-0.01f * static_cast<float>(i), 0.0f, 0.0f);
      pts.emplace_back(0.3f + 0.01f * static_cast<float>(i), 0.0f, 0.0f);
    }
    pts.emplace_back(0.155f, 0.0f, 0.0f);
    const auto c = cluster_dbscan(pts, {.eps = 0.16, .min_points = 5});
    REQUIRE(c.cluster_count == 2);
    CHECK(c.labels.back() == c.labels[1]);  // x = 0.3 is 0.14 away, x = 0 is 0.16
  }
}

TEST_CASE("cluster_dbscan: threads, index subsets, empty and hole-only clouds",
          "[segmentation][threads]") {
  const auto pts = ht::blobs(11, 3000, 5, 0.03, 3000, 0.5);
  const auto one = cluster_dbscan(pts, {.eps = 0.015, .min_points = 8});
  for (const int t : {2, 3, 0}) {
    const auto other = cluster_dbscan(pts, {.eps = 0.015, .min_points = 8, .num_threads = t});
    CHECK(other.labels == one.labels);
  }
  check_clustering(pts, one);
  // An index subset: one label per entry, the same as clustering a copy of those points.
  std::vector<std::uint32_t> idx;
  std::vector<Eigen::Vector3f> copy;
  for (std::uint32_t i = static_cast<std::uint32_t>(pts.size()); i-- > 0;) {
    if (i % 3 != 0) {
      idx.push_back(i);
      copy.push_back(pts[i]);
    }
  }
  const auto sub = cluster_dbscan(pts, idx, {.eps = 0.015, .min_points = 8});
  const auto direct = cluster_dbscan(copy, {.eps = 0.015, .min_points = 8});
  CHECK(sub.labels == direct.labels);
  const auto members = handpose::cluster_members(sub, idx);
  REQUIRE(members.size() == static_cast<std::size_t>(sub.cluster_count));
  for (std::size_t k = 0; k < members.size(); ++k) {
    CHECK(members[k].size() == sub.sizes[k]);
    CHECK(std::all_of(members[k].begin(), members[k].end(), [](auto i) { return i % 3 != 0; }));
  }

  const std::vector<Eigen::Vector3f> empty;
  const auto e = cluster_dbscan(empty);
  CHECK(e.status == Status::too_few_points);
  CHECK(e.labels.empty());
  CHECK(e.cluster_count == 0);
  const std::vector<Eigen::Vector3f> holes(10, Eigen::Vector3f(nan_f, nan_f, nan_f));
  const auto h = cluster_dbscan(holes);
  CHECK(h.status == Status::too_few_points);
  CHECK(h.labels == std::vector<std::int32_t>(10, -1));
  CHECK(h.skipped_nonfinite == 10);
  CHECK_THROWS_WITH(cluster_dbscan(empty, {.eps = 0.0}), Contains("eps"));
  CHECK_THROWS_WITH(cluster_dbscan(empty, {.min_points = 0}), Contains("min_points"));
  CHECK_THROWS_WITH(cluster_dbscan(empty, {.num_threads = -2}), Contains("num_threads"));
  const std::vector<std::uint32_t> bad{3};
  CHECK_THROWS_WITH(cluster_dbscan(empty, bad), Contains("out of range"));
}

TEST_CASE("cluster_dbscan: a huge extent for eps (the coarse grid) is still exact",
          "[segmentation]") {
  // Clumps kilometres apart with eps = 1 mm: more than 2^21 cells of eps/sqrt(3) a side.
  handpose::Rng rng(3);
  std::vector<Eigen::Vector3f> pts;
  for (int b = 0; b < 6; ++b) {
    const Eigen::Vector3d c = ht::uniform_point(rng, 5000.0);
    for (int i = 0; i < 40; ++i)
      pts.push_back((c + ht::gaussian_vector(rng, 0.0008)).cast<float>());
  }
  // float spacing at 5 km is about 0.5 mm: the geometry is coarse, the answer still exact.
  const auto c = cluster_dbscan(pts, {.eps = 0.001, .min_points = 3});
  check_against(pts, c, brute_dbscan(pts, 0.001, 3));
}

TEST_CASE("a ClusterWorkspace reused over inputs of every size gives fresh results",
          "[segmentation]") {
  handpose::ClusterWorkspace ws;
  // Large, then small, then a subset, then the coarse grid, then large again: each call must
  // equal a call with buffers of its own (nothing left over from the one before).
  const auto big = ht::blobs(21, 2000, 3, 0.02, 1000);
  const auto small = ht::blobs(22, 40, 2, 0.01, 30);
  std::vector<std::uint32_t> idx;
  for (std::uint32_t i = 0; i < big.size(); i += 2)
    idx.push_back(i);
  std::vector<Eigen::Vector3f> far;
  handpose::Rng rng(4);
  for (int b = 0; b < 3; ++b) {
    const Eigen::Vector3d c = ht::uniform_point(rng, 5000.0);
    for (int i = 0; i < 30; ++i)
      far.push_back((c + ht::gaussian_vector(rng, 0.0008)).cast<float>());
  }
  const handpose::DbscanParams p{.eps = 0.01, .min_points = 6};
  for (int round = 0; round < 2; ++round) {
    CHECK(cluster_dbscan(big, p, ws).labels == cluster_dbscan(big, p).labels);
    CHECK(cluster_dbscan(small, p, ws).labels == cluster_dbscan(small, p).labels);
    CHECK(cluster_dbscan(big, idx, p, ws).labels == cluster_dbscan(big, idx, p).labels);
    const handpose::DbscanParams fine{.eps = 0.001, .min_points = 3};
    CHECK(cluster_dbscan(far, fine, ws).labels == cluster_dbscan(far, fine).labels);
    const handpose::EuclideanClusterParams e{.tolerance = 0.01, .min_cluster_size = 5};
    CHECK(handpose::euclidean_clusters(big, e, ws).labels ==
          handpose::euclidean_clusters(big, e).labels);
    // A bad index throws and leaves the workspace usable.
    const std::vector<std::uint32_t> bad{0, 1, static_cast<std::uint32_t>(small.size())};
    CHECK_THROWS_WITH(cluster_dbscan(small, bad, p, ws), Contains("out of range"));
    const std::vector<Eigen::Vector3f> none;
    CHECK(cluster_dbscan(none, p, ws).status == Status::too_few_points);
  }
}

TEST_CASE("euclidean_clusters: components within the tolerance, sizes filtered", "[segmentation]") {
  const auto pts = ht::blobs(5, 150, 6, 0.01, 200);
  const auto all = handpose::euclidean_clusters(pts, {.tolerance = 0.01});
  check_against(pts, all, brute_dbscan(pts, 0.01, 1));
  check_clustering(pts, all);
  const auto sized = handpose::euclidean_clusters(
      pts, {.tolerance = 0.01, .min_cluster_size = 20, .max_cluster_size = 150});
  check_clustering(pts, sized);
  for (const auto s : sized.sizes) {
    CHECK(s >= 20);
    CHECK(s <= 150);
  }
  // Every kept cluster is one of the unfiltered ones, whole.
  std::size_t kept = 0;
  for (const auto s : all.sizes)
    kept += s >= 20 && s <= 150 ? 1 : 0;
  CHECK(static_cast<std::size_t>(sized.cluster_count) == kept);
  CHECK_THROWS_WITH(
      handpose::euclidean_clusters(pts, {.min_cluster_size = 5, .max_cluster_size = 4}),
      Contains("min_cluster_size"));
}

TEST_CASE("kmeans: k-means++ and Lloyd separate blobs, seeded and thread-independent",
          "[segmentation][threads]") {
  // Three well separated blobs.
  std::vector<Eigen::Vector3f> pts;
  handpose::Rng rng(4);
  const Eigen::Vector3d centres[3] = {{0, 0, 1}, {0.5, 0, 1}, {0, 0.5, 1.5}};
  std::vector<int> truth;
  for (int b = 0; b < 3; ++b) {
    for (int i = 0; i < 500 + 200 * b; ++i) {
      pts.push_back((centres[b] + ht::gaussian_vector(rng, 0.03)).cast<float>());
      truth.push_back(b);
    }
  }
  pts.emplace_back(nan_f, 0.0f, 0.0f);
  truth.push_back(-1);
  const auto c = handpose::kmeans(pts, {.k = 3, .seed = 1});
  REQUIRE(c.ok());
  CHECK(c.cluster_count == 3);
  CHECK(c.labels.back() == -1);
  check_clustering(pts, c);
  // Largest first: blob 2 (900 points) is cluster 0, and every blob maps to one cluster.
  std::map<int, std::int32_t> map;
  std::size_t wrong = 0;
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
    const auto [it, fresh] = map.emplace(truth[i], c.labels[i]);
    wrong += it->second != c.labels[i] ? 1 : 0;
  }
  CHECK(wrong == 0);
  CHECK(map[2] == 0);
  CHECK((c.centroids[0] - centres[2]).norm() < 0.01);
  for (const int t : {2, 0}) {
    const auto other = handpose::kmeans(pts, {.k = 3, .seed = 1, .num_threads = t});
    CHECK(other.labels == c.labels);
    CHECK(other.centroids == c.centroids);
  }
  CHECK(handpose::kmeans(pts, {.k = 3, .seed = 1}).labels == c.labels);
  CHECK(c.iterations >= 1);

  const std::vector<Eigen::Vector3f> two{{0, 0, 0}, {1, 1, 1}};
  CHECK(handpose::kmeans(two, {.k = 3}).status == Status::too_few_points);
  const std::vector<Eigen::Vector3f> same(10, Eigen::Vector3f(1, 2, 3));
  CHECK(handpose::kmeans(same, {.k = 2}).status == Status::degenerate);
  const auto single = handpose::kmeans(same, {.k = 1});
  CHECK(single.ok());
  CHECK(single.sizes == std::vector<std::uint32_t>{10});
  CHECK_THROWS_WITH(handpose::kmeans(two, {.k = 0}), Contains("k must"));
  CHECK_THROWS_WITH(handpose::kmeans(two, {.tolerance = -1.0}), Contains("tolerance"));
}

TEST_CASE("a real tabletop: remove the table, cluster, and find the milk carton",
          "[segmentation][real]") {
  // PCL's test scene (Kinect, 640x480) and the carton cut out of it (milk.pcd: exact copies
  // of scene points, so it is a ground-truth mask).
  const auto scene = ht::read_pcd(ht::real_data("pcl_test/milk_cartoon_all_small_clorox.pcd"));
  const auto milk = ht::read_pcd(ht::real_data("pcl_test/milk.pcd"));
  REQUIRE(scene.width == 640);
  REQUIRE(scene.height == 480);
  const auto frame = handpose::organized(scene.points, scene.width, scene.height);
  const auto bg =
      handpose::remove_planes(frame, {.ransac = {.distance_threshold = 0.01}, .max_planes = 1});
  REQUIRE(bg.planes.size() == 1);
  const auto c = cluster_dbscan(frame, bg.remaining, {.eps = 0.01, .min_points = 10});
  REQUIRE(c.cluster_count > 0);
  // The carton's points in the scene, by exact coordinates.
  const auto key = [](const Eigen::Vector3f& p) {
    std::uint32_t b[3];
    std::memcpy(b, p.data(), sizeof b);
    return (static_cast<std::uint64_t>(b[0]) * 0x9e3779b97f4a7c15ull) ^
           (static_cast<std::uint64_t>(b[1]) << 21) ^ b[2];
  };
  std::unordered_multimap<std::uint64_t, Eigen::Vector3f> carton;
  for (const auto& p : milk.points)
    carton.emplace(key(p), p);
  std::vector<std::uint8_t> in_carton(scene.points.size(), 0);
  std::size_t carton_points = 0;
  for (std::size_t i = 0; i < scene.points.size(); ++i) {
    const auto& p = scene.points[i];
    if (!handpose::is_finite_point(p))
      continue;
    const auto [a, b] = carton.equal_range(key(p));
    if (std::any_of(a, b, [&](const auto& kv) { return kv.second == p; })) {
      in_carton[i] = 1;
      ++carton_points;
    }
  }
  REQUIRE(carton_points == milk.points.size());
  double best_iou = 0.0;
  for (const auto& members : handpose::cluster_members(c, bg.remaining)) {
    std::size_t inter = 0;
    for (const auto i : members)
      inter += in_carton[i];
    best_iou = std::max(best_iou, static_cast<double>(inter) /
                                      static_cast<double>(members.size() + carton_points - inter));
  }
  CHECK(best_iou >= 0.9);
}
