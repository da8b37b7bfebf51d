// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numbers>
#include <memory>
#include <span>
#include <utility>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <handpose/detail/simd.hpp>
#include <handpose/cloud/concept.hpp>
#include <handpose/core/random.hpp>
#include <handpose/core/status.hpp>
#include <handpose/detail/parallel.hpp>
#include <handpose/segmentation/common.hpp>

namespace handpose {

/// Parameters of fit_plane_ransac(). Defaults suit Kinect-like depth data in metres.
struct PlaneRansacParams {
  /// [m] a point within this distance of a plane is in its consensus set. The paper used
  /// 0.1 m (its figure also shows 0.16 and 0.01); 0.02 m keeps a hand resting near a wall.
  double distance_threshold = 0.02;
  int max_iterations = 1000;  ///< minimal samples drawn at most (paper: 1000)
  /// Stop once a sample free of outliers has been drawn with this probability:
  /// k = log(1 - confidence) / log(1 - w^3), w the best inlier share so far. 1 = always draw
  /// max_iterations samples.
  double confidence = 0.99;
  std::uint64_t seed = 0;
  int num_threads = 1;  ///< 0 = all cores; the result does not depend on it
  /// Hypotheses are scored on this many randomly drawn points; the best `verify_candidates`
  /// of them are then counted on every point. 0 = score every hypothesis on every point.
  std::size_t scoring_points = 4096;
  int verify_candidates = 4;
  /// Least-squares (PCA) refits of the best consensus set on all its points, the inliers
  /// collected again after each: the first always, further ones while they grow the set
  /// (before them, the refit is iterated on the scoring points). 0 = report the best
  /// minimal-sample plane.
  int refinements = 1;

  void validate() const {
    if (!(distance_threshold > 0.0) || !std::isfinite(distance_threshold)) {
      throw std::invalid_argument("PlaneRansacParams: distance_threshold must be > 0 and finite");
    }
    if (max_iterations < 1)
      throw std::invalid_argument("PlaneRansacParams: max_iterations must be >= 1");
    if (!(confidence > 0.0 && confidence <= 1.0)) {
      throw std::invalid_argument("PlaneRansacParams: confidence must be in (0, 1]");
    }
    if (num_threads < 0)
      throw std::invalid_argument("PlaneRansacParams: num_threads must be >= 0");
    if (verify_candidates < 1)
      throw std::invalid_argument("PlaneRansacParams: verify_candidates must be >= 1");
    if (refinements < 0)
      throw std::invalid_argument("PlaneRansacParams: refinements must be >= 0");
  }
};

/// Result of fit_plane_ransac().
struct PlaneFit {
  /// (n, d) with |n| = 1 and n.p + d = 0 on the plane; the sign makes d >= 0, so n points to
  /// the side of the origin (towards the sensor, for points in camera coordinates).
  Eigen::Vector4d plane = Eigen::Vector4d::Zero();
  /// Cloud indices of the points within distance_threshold of `plane`, ascending.
  std::vector<std::uint32_t> inliers;
  int iterations = 0;                 ///< minimal samples drawn
  double rms_distance = 0.0;          ///< [m] RMS distance of the inliers to the plane
  std::size_t skipped_nonfinite = 0;  ///< non-finite input points
  Status status = Status::too_few_points;
  [[nodiscard]] bool ok() const noexcept { return status == Status::ok; }
  /// Signed distance [m] of p to the plane (positive on the origin's side).
  [[nodiscard]] double signed_distance(const Eigen::Vector3d& p) const {
    return plane.head<3>().dot(p) + plane[3];
  }
};

namespace detail {

/// A plane n.p + d = 0 (|n| = 1) with d >= 0 (n towards the origin's side); for a plane
/// through the origin, the first non-zero component of n is made negative.
[[nodiscard]] inline Eigen::Vector4d oriented_plane(const Eigen::Vector3d& n,
                                                    const Eigen::Vector3d& point) {
  Eigen::Vector3d u = n.normalized();
  double d = -u.dot(point);
  bool flip = d < 0.0;
  if (d == 0.0) {
    for (int a = 0; a < 3; ++a) {
      if (u[a] != 0.0) {
        flip = u[a] > 0.0;
        break;
      }
    }
  }
  if (flip) {
    u = -u;
    d = -d;
  }
  return {u.x(), u.y(), u.z(), d};
}

/// Inlier moments for the least-squares refit, relative to a reference point.
struct PlaneMoments {
  std::size_t count = 0;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sum_pp = Eigen::Matrix3d::Zero();
  double sum_d2 = 0.0;  // squared plane distances
  void merge(const PlaneMoments& o) {
    count += o.count;
    sum += o.sum;
    sum_pp += o.sum_pp;
    sum_d2 += o.sum_d2;
  }
};

/// The least-squares plane of the moments (the eigenvector of the smallest eigenvalue of the
/// covariance), or nothing when the points are collinear or coincident.
[[nodiscard]] inline bool pca_plane(const PlaneMoments& m, const Eigen::Vector3d& ref,
                                    Eigen::Vector4d& plane) {
  if (m.count < 3)
    return false;
  const double inv = 1.0 / static_cast<double>(m.count);
  const Eigen::Vector3d mean = m.sum * inv;
  const Eigen::Matrix3d cov = m.sum_pp * inv - mean * mean.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  if (es.info() != Eigen::Success)
    return false;
  const Eigen::Vector3d ev = es.eigenvalues();  // ascending
  if (!(ev[1] > 1e-12 * std::max(ev[2], std::numeric_limits<double>::min())))
    return false;  // collinear: the plane is undetermined
  plane = oriented_plane(es.eigenvectors().col(0), mean + ref);
  return true;
}

}  // namespace detail

/// RANSAC plane fit (Fischler & Bolles 1981), the paper's background subtraction.
///
/// Minimal samples of 3 distinct finite points (collinear samples are drawn but give no
/// hypothesis); each hypothesis is scored by its consensus (points within distance_threshold)
/// on `scoring_points` random points; sampling stops adaptively at `confidence` or at
/// max_iterations. The best `verify_candidates` hypotheses are counted on every point, the best
/// is refit by least squares (PCA of its inliers) and its inliers are collected again (and
/// refit again while that grows the set). `inliers` are always exactly the points within the
/// threshold of `plane`.
///
/// @return  Status::too_few_points (fewer than 3 finite points), Status::degenerate (every
///          sample was collinear: all points on a line, or coincident).
/// @note    Seeded: the same input and seed give the same plane for every num_threads.
///          O(max_iterations * scoring_points + n).
/// @code
///   const auto wall = handpose::fit_plane_ransac(cloud, {.distance_threshold = 0.01});
///   if (wall.ok()) remove(wall.inliers);
/// @endcode
template <point_cloud Cloud>
[[nodiscard]] PlaneFit fit_plane_ransac(const Cloud& cloud, const PlaneRansacParams& params = {});

/// The same on cloud[indices] (an index subset, without copying); `inliers` are cloud indices.
/// @throws std::invalid_argument for an index out of range
template <point_cloud Cloud>
[[nodiscard]] PlaneFit fit_plane_ransac(const Cloud& cloud, std::span<const std::uint32_t> indices,
                                        const PlaneRansacParams& params = {});

namespace detail {

/// The input of a plane fit without a copy: the whole cloud, or cloud[indices].
template <point_cloud Cloud>
struct PlaneInput {
  const Cloud& cloud;
  std::span<const std::uint32_t> indices;  // empty: the whole cloud
  std::size_t n;

  [[nodiscard]] std::uint32_t id(std::size_t k) const {
    return indices.empty() ? static_cast<std::uint32_t>(k) : indices[k];
  }
  [[nodiscard]] Eigen::Vector3d point(std::size_t k) const { return point3d(cloud, id(k)); }
};

inline constexpr std::size_t plane_block = 16384;  // points per block of a pass
// Point evaluations a batch of hypotheses must hold before it is scored on several threads.
inline constexpr double parallel_min_work = 2.0 * 1024 * 1024;
inline constexpr std::size_t plane_chunk = 64;  // points read into float arrays at once
static_assert(plane_chunk == 64, "a chunk's sides are 64-bit masks (append_bits)");

/// Reads the input 64 points at a time into float arrays relative to ref (NaN for holes and
/// for the padding of a short last chunk) and calls fn(first, len, X, Y, Z) on each, over
/// fixed blocks of points (the block index goes to fn_block(b) first). A float cloud's
/// differences are taken in float (one rounding, as a double difference cast to float).
template <point_cloud Cloud, class BlockFn>
void for_each_chunk(const PlaneInput<Cloud>& in, const Eigen::Vector3d& ref, int num_threads,
                    const BlockFn& block_fn) {
  for_each_block(in.n, plane_block, num_threads,
                 [&](std::size_t first, std::size_t last, std::size_t b) {
                   auto fn = block_fn(b, first, last);
                   alignas(16) float X[plane_chunk], Y[plane_chunk], Z[plane_chunk];
                   const Eigen::Vector3f fref = ref.cast<float>();
                   const bool whole = in.indices.empty();
                   for (std::size_t c0 = first; c0 < last; c0 += plane_chunk) {
                     const std::size_t len = std::min(plane_chunk, last - c0);
                     const auto read = [&](std::size_t j, std::size_t id) {
                       if constexpr (std::is_same_v<scalar_of<Cloud>, float>) {
                         const Eigen::Vector3f q = point_at(in.cloud, id);
                         X[j] = q.x() - fref.x();
                         Y[j] = q.y() - fref.y();
                         Z[j] = q.z() - fref.z();
                       } else {
                         const Eigen::Vector3d r = point3d(in.cloud, id) - ref;
                         X[j] = static_cast<float>(r.x());
                         Y[j] = static_cast<float>(r.y());
                         Z[j] = static_cast<float>(r.z());
                       }
                     };
                     if (whole) {  // (one loop each: the test is not made per point)
                       for (std::size_t j = 0; j < len; ++j)
                         read(j, c0 + j);
                     } else {
                       for (std::size_t j = 0; j < len; ++j)
                         read(j, in.indices[c0 + j]);
                     }
                     for (std::size_t j = len; j < plane_chunk; ++j)
                       X[j] = Y[j] = Z[j] = std::numeric_limits<float>::quiet_NaN();
                     fn(c0, len, X, Y, Z);
                   }
                   fn.finish();
                 });
}

using simd::f4;
using simd::i4;

[[nodiscard]] inline f4 f4_load(const float* p) {
  f4 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
[[nodiscard]] inline f4 f4_mask(f4 v, i4 m) {
  return reinterpret_cast<f4>(reinterpret_cast<i4>(v) & m);
}
[[nodiscard]] inline double f4_sum(f4 v) {
  return static_cast<double>(v[0]) + v[1] + v[2] + v[3];
}

/// Adds the count and moments of a chunk of 64 points (float arrays) within t of each plane.
/// Planes from index `full` on get only the count.
inline void chunk_moments(std::span<const Eigen::Vector4d> planes, std::size_t full, f4 t,
                          const float* X, const float* Y, const float* Z, PlaneMoments* m) {
  const f4 one = f4{} + 1.0f;
  for (std::size_t h = full; h < planes.size(); ++h) {
    const f4 a = f4{} + static_cast<float>(planes[h][0]);
    const f4 b = f4{} + static_cast<float>(planes[h][1]);
    const f4 c = f4{} + static_cast<float>(planes[h][2]);
    const f4 d = f4{} + static_cast<float>(planes[h][3]);
    i4 count{};
    for (std::size_t j = 0; j < plane_chunk; j += 4) {
      const f4 dist = a * f4_load(X + j) + b * f4_load(Y + j) + c * f4_load(Z + j) + d;
      count -= (dist <= t) & (dist >= -t);  // -1 per lane within; never for NaN
    }
    m[h].count += static_cast<std::size_t>(count[0] + count[1] + count[2] + count[3]);
  }
  for (std::size_t h = 0; h < std::min(full, planes.size()); ++h) {
    const f4 a = f4{} + static_cast<float>(planes[h][0]);
    const f4 b = f4{} + static_cast<float>(planes[h][1]);
    const f4 c = f4{} + static_cast<float>(planes[h][2]);
    const f4 d = f4{} + static_cast<float>(planes[h][3]);
    f4 s[11] = {};  // count, x, y, z, xx, xy, xz, yy, yz, zz, d^2
    for (std::size_t j = 0; j < plane_chunk; j += 4) {
      const f4 x = f4_load(X + j), y = f4_load(Y + j), z = f4_load(Z + j);
      const f4 dist = a * x + b * y + c * z + d;
      const i4 in = (dist <= t) & (dist >= -t);  // never for NaN
      const f4 wx = f4_mask(x, in), wy = f4_mask(y, in), wz = f4_mask(z, in);
      const f4 wd = f4_mask(dist, in);
      s[0] += f4_mask(one, in);
      s[1] += wx;
      s[2] += wy;
      s[3] += wz;
      s[4] += wx * wx;
      s[5] += wx * wy;
      s[6] += wx * wz;
      s[7] += wy * wy;
      s[8] += wy * wz;
      s[9] += wz * wz;
      s[10] += wd * wd;
    }
    PlaneMoments& mh = m[h];
    mh.count += static_cast<std::size_t>(f4_sum(s[0]));
    mh.sum += Eigen::Vector3d(f4_sum(s[1]), f4_sum(s[2]), f4_sum(s[3]));
    const double xy = f4_sum(s[5]), xz = f4_sum(s[6]), yz = f4_sum(s[8]);
    Eigen::Matrix3d pp;
    pp << f4_sum(s[4]), xy, xz, xy, f4_sum(s[7]), yz, xz, yz, f4_sum(s[9]);
    mh.sum_pp += pp;
    mh.sum_d2 += f4_sum(s[10]);
  }
}

/// Count of the points within thr of each plane, in one pass, and the least-squares moments
/// (relative to ref) of those of the first `full` planes: float lanes over each chunk of 64,
/// double beyond.
template <point_cloud Cloud>
std::vector<PlaneMoments> plane_moments(const PlaneInput<Cloud>& in, const Eigen::Vector3d& ref,
                                        std::span<const Eigen::Vector4d> planes, double thr,
                                        int num_threads, std::size_t full = 1) {
  const std::size_t k = planes.size();
  std::vector<PlaneMoments> parts(((in.n + plane_block - 1) / plane_block) * k);
  struct Block {
    PlaneMoments* m;
    std::span<const Eigen::Vector4d> planes;
    std::size_t full;
    f4 t;
    void operator()(std::size_t, std::size_t, const float* X, const float* Y, const float* Z) {
      chunk_moments(planes, full, t, X, Y, Z, m);
    }
    void finish() {}
  };
  for_each_chunk(in, ref, num_threads, [&](std::size_t b, std::size_t, std::size_t) {
    return Block{parts.data() + b * k, planes, full, f4{} + static_cast<float>(thr)};
  });
  std::vector<PlaneMoments> total(k);
  for (std::size_t i = 0; i < parts.size(); ++i)
    total[i % k].merge(parts[i]);
  return total;
}

/// The indices of the points within thr of a plane (relative to ref), ascending in input
/// order, their sum of squared distances, and the non-finite points. Float decides, except
/// within its rounding of the threshold, where double does on the same coordinates. `rest`
/// (optional) receives every other finite input point's index, in input order.
template <point_cloud Cloud>
void plane_collect(const PlaneInput<Cloud>& in, const Eigen::Vector3d& ref,
                   const Eigen::Vector4d& h, double thr, int num_threads,
                   std::vector<std::uint32_t>& inliers, double& sum_d2, std::size_t& nonfinite,
                   std::vector<std::uint32_t>* rest = nullptr) {
  const std::size_t blocks = (in.n + plane_block - 1) / plane_block;
  // One worker appends to `inliers` itself (reserved, so only the pages written are ever
  // touched: a fresh page costs more than the test); several fill a vector per block. Each
  // chunk's inliers and rest are bit masks, appended a run of consecutive points at a time.
  const bool direct = worker_count(num_threads) == 1 || blocks == 1;
  struct Part {
    std::vector<std::uint32_t> own, own_rest;
    std::vector<std::uint32_t>* out = nullptr;
    std::vector<std::uint32_t>* rest = nullptr;
    double d2 = 0.0;
    std::size_t bad = 0;
  };
  std::vector<Part> parts(blocks);
  inliers.clear();
  if (rest != nullptr)
    rest->clear();
  if (direct) {
    inliers.reserve(in.n);
    if (rest != nullptr)
      rest->reserve(in.n);
  }
  struct Block {
    const PlaneInput<Cloud>* in;
    const Eigen::Vector3d* ref;
    const Eigen::Vector4d* h;
    double thr;
    Part* part;
    f4 a, b, c, d, t;
    // |v| by clearing the sign bit.
    static f4 abs4(f4 v) { return reinterpret_cast<f4>(reinterpret_cast<i4>(v) & 0x7fffffff); }
    // Bit l of the result: lane l of m is set.
    static std::uint64_t bits4(i4 m) {
      const i4 b = m & i4{1, 2, 4, 8};
      return static_cast<std::uint64_t>(b[0] | b[1] | b[2] | b[3]);
    }
    void operator()(std::size_t c0, std::size_t len, const float* X, const float* Y,
                    const float* Z) {
      // One vectorised pass: each point's side as bits, the inliers' squared distances, and
      // whether any point lies within float rounding of the threshold (about 1e-7 of the
      // coordinates), where double decides below.
      std::uint64_t in_bits = 0, rest_bits = 0;  // bit j: point j is an inlier / finite off
      i4 near_any{};
      i4 finite_lanes{};  // -1 per finite lane
      f4 d2v{};
      const f4 tiny = f4{} + 1e-6f;
      for (std::size_t j = 0; j < plane_chunk; j += 4) {
        const f4 x = f4_load(X + j), y = f4_load(Y + j), z = f4_load(Z + j);
        const f4 dist = a * x + b * y + c * z + d;
        const i4 inl = (dist <= t) & (dist >= -t);  // never for NaN
        // A non-finite coordinate makes the distance non-finite (0 x inf is NaN too).
        const i4 finite = (dist - dist) == f4{};
        const f4 wd = f4_mask(dist, inl);
        d2v += wd * wd;
        near_any |= abs4(abs4(dist) - t) <= tiny * (f4{} + 1.0f + abs4(x) + abs4(y) + abs4(z));
        finite_lanes += finite;
        in_bits |= bits4(inl) << j;
        rest_bits |= bits4(finite & ~inl) << j;
      }
      // The padding lanes of a short chunk are NaN: not finite, and not holes of the cloud.
      part->bad += len - static_cast<std::size_t>(-(finite_lanes[0] + finite_lanes[1] +
                                                    finite_lanes[2] + finite_lanes[3]));
      const auto id = [&](std::size_t j) { return in->id(c0 + j); };
      if ((near_any[0] | near_any[1] | near_any[2] | near_any[3]) == 0) [[likely]] {
        part->d2 += f4_sum(d2v);
        append_bits(*part->out, in_bits, id);
        if (part->rest != nullptr)
          append_bits(*part->rest, rest_bits, id);
        return;
      }
      // Within float rounding of the threshold: double decides on the same coordinates, and
      // gives the squared distance.
      alignas(16) float D[plane_chunk];
      for (std::size_t j = 0; j < plane_chunk; j += 4) {
        const f4 dist = a * f4_load(X + j) + b * f4_load(Y + j) + c * f4_load(Z + j) + d;
        std::memcpy(D + j, &dist, sizeof dist);
      }
      double d2 = 0.0;
      for (std::size_t j = 0; j < len; ++j) {
        const std::uint64_t bit = std::uint64_t{1} << j;
        double dj = static_cast<double>(D[j]);
        if ((rest_bits | in_bits) & bit &&
            std::abs(std::abs(D[j]) - static_cast<float>(thr)) <=
                1e-6f * (1.0f + std::abs(X[j]) + std::abs(Y[j]) + std::abs(Z[j]))) {
          dj = h->template head<3>().dot(in->point(c0 + j) - *ref) + (*h)[3];
          const bool inside = std::abs(dj) <= thr;
          in_bits = inside ? in_bits | bit : in_bits & ~bit;
          rest_bits = inside ? rest_bits & ~bit : rest_bits | bit;
        }
        d2 += in_bits & bit ? dj * dj : 0.0;
      }
      part->d2 += d2;
      append_bits(*part->out, in_bits, id);
      if (part->rest != nullptr)
        append_bits(*part->rest, rest_bits, id);
    }
    void finish() {}
  };
  const auto f = [&](int i) { return f4{} + static_cast<float>(h[i]); };
  for_each_chunk(in, ref, num_threads, [&](std::size_t b, std::size_t first, std::size_t last) {
    Part& part = parts[b];
    part.out = direct ? &inliers : &part.own;
    if (rest != nullptr)
      part.rest = direct ? rest : &part.own_rest;
    if (!direct) {
      part.own.reserve(last - first);
      if (rest != nullptr)
        part.own_rest.reserve(last - first);
    }
    return Block{&in,  &ref, &h,   thr,  &parts[b],
                 f(0), f(1), f(2), f(3), f4{} + static_cast<float>(thr)};
  });
  sum_d2 = 0.0;
  nonfinite = 0;
  if (!direct) {
    std::size_t total = 0;
    for (const auto& p : parts)
      total += p.own.size();
    inliers.reserve(total);
    for (const auto& p : parts)
      inliers.insert(inliers.end(), p.own.begin(), p.own.end());
    if (rest != nullptr) {
      rest->reserve(in.n - total);
      for (const auto& p : parts)
        rest->insert(rest->end(), p.own_rest.begin(), p.own_rest.end());
    }
  }
  for (const auto& p : parts) {
    sum_d2 += p.d2;
    nonfinite += p.bad;
  }
}

/// `inliers_buffer` (optional) lends its capacity to the fit's inliers (remove_planes passes
/// the buffers of the last frame's planes: a fresh page costs more than the test per point).
/// `rest` (optional) receives, when the fit is ok, the index of every finite input point that
/// is not an inlier, in input order (found in the same pass as the inliers).
template <point_cloud Cloud>
PlaneFit plane_ransac(const PlaneInput<Cloud>& in, const PlaneRansacParams& p,
                      std::vector<std::uint32_t>* inliers_buffer = nullptr,
                      std::vector<std::uint32_t>* rest = nullptr) {
  PlaneFit fit;
  if (inliers_buffer != nullptr) {
    fit.inliers.swap(*inliers_buffer);
    fit.inliers.clear();
  }
  const std::size_t n = in.n;
  Rng rng(p.seed);
  // Finite points are drawn by rejection (no copy of the cloud). Once that keeps failing,
  // they are counted and indexed: a cloud with fewer than 3 finite points ends here.
  std::vector<std::uint32_t> finite;  // filled only for clouds that are mostly holes
  bool counted = false;
  const auto draw = [&]() -> std::size_t {
    if (!counted) {
      for (int attempt = 0; attempt < 64; ++attempt) {
        const auto k = static_cast<std::size_t>(rng.below(n));
        if (is_finite_point(in.point(k)))
          return k;
      }
      counted = true;
      for (std::size_t k = 0; k < n; ++k) {
        if (is_finite_point(in.point(k)))
          finite.push_back(static_cast<std::uint32_t>(k));
      }
    }
    return finite.empty() ? n : finite[rng.below(finite.size())];
  };
  const auto count_finite = [&]() {
    std::size_t c = 0;
    for (std::size_t k = 0; k < n && c < 3; ++k)
      c += is_finite_point(in.point(k)) ? 1 : 0;
    return c;
  };
  if (n < 3 || count_finite() < 3) {
    std::size_t bad = 0;
    for (std::size_t k = 0; k < n; ++k)
      bad += is_finite_point(in.point(k)) ? 0 : 1;
    fit.skipped_nonfinite = bad;
    return fit;  // too_few_points
  }
  const Eigen::Vector3d ref = in.point(draw());  // against cancellation far from the origin
  // 1. The scoring points: random finite points, with repeats (all points when few), in
  //    float relative to ref, a structure of arrays for a vectorised count.
  const bool all = p.scoring_points == 0 || p.scoring_points >= n;
  std::vector<float> sx, sy, sz;
  std::size_t scored = 0;  // scoring points (before padding)
  {
    std::vector<std::uint32_t> pick;
    if (all) {
      for (std::size_t k = 0; k < n; ++k) {
        if (is_finite_point(in.point(k)))
          pick.push_back(static_cast<std::uint32_t>(k));
      }
    } else {
      // Stratified: one random point in each of `scoring_points` equal runs of the input
      // (ascending, so memory is read forwards), a hole replaced by any random finite point.
      pick.resize(p.scoring_points);
      const double stride = static_cast<double>(n) / static_cast<double>(pick.size());
      for (std::size_t i = 0; i < pick.size(); ++i) {
        const auto lo = static_cast<std::size_t>(stride * static_cast<double>(i));
        const auto hi =
            std::max(lo + 1, static_cast<std::size_t>(stride * static_cast<double>(i + 1)));
        std::size_t k = lo + static_cast<std::size_t>(rng.below(std::min(hi, n) - lo));
        if (!is_finite_point(in.point(k)))
          k = draw();
        pick[i] = static_cast<std::uint32_t>(k);
      }
    }
    scored = pick.size();
    // Padded with NaN (never an inlier) to whole chunks of the vectorised kernels.
    const std::size_t padded = (pick.size() + plane_chunk - 1) / plane_chunk * plane_chunk;
    sx.assign(padded, std::numeric_limits<float>::quiet_NaN());
    sy.assign(padded, std::numeric_limits<float>::quiet_NaN());
    sz.assign(padded, std::numeric_limits<float>::quiet_NaN());
    for (std::size_t i = 0; i < pick.size(); ++i) {
      const Eigen::Vector3d q = in.point(pick[i]) - ref;
      sx[i] = static_cast<float>(q.x());
      sy[i] = static_cast<float>(q.y());
      sz[i] = static_cast<float>(q.z());
    }
  }
  const std::size_t m = sx.size();  // padded
  const auto fthr = static_cast<float>(p.distance_threshold);
  const auto score = [&](const Eigen::Vector4d& h) {  // h relative to ref
    const auto a = static_cast<float>(h[0]);
    const auto b = static_cast<float>(h[1]);
    const auto c = static_cast<float>(h[2]);
    const auto d = static_cast<float>(h[3]);
    std::uint32_t count = 0;  // an integer sum: the compiler vectorises it
    for (std::size_t i = 0; i < m; ++i)
      count += std::abs(a * sx[i] + b * sy[i] + c * sz[i] + d) <= fthr ? 1u : 0u;
    return count;
  };
  // 2. Hypotheses: samples drawn in order from one stream, scored a batch at a time (in
  //    parallel), then walked in order for the best and the adaptive stop.
  struct Hypothesis {
    Eigen::Vector4d plane;  // relative to ref
    std::uint32_t score = 0;
    bool valid = false;
  };
  // The batch only sets how many hypotheses are scored ahead of the in-order walk, so it may
  // follow the thread count without changing the result.
  const std::size_t batch = 8 * worker_count(p.num_threads);
  std::vector<Hypothesis> hyps;
  std::vector<Hypothesis> top;  // best verify_candidates by score (ties: earlier first)
  const auto keep = static_cast<std::size_t>(p.verify_candidates);
  double needed = static_cast<double>(p.max_iterations);
  const double log_fail = std::log(1.0 - p.confidence);  // -inf for confidence 1
  int drawn = 0;
  bool any_valid = false;
  while (drawn < p.max_iterations && static_cast<double>(drawn) < needed) {
    const std::size_t count =
        std::min<std::size_t>(batch, static_cast<std::size_t>(p.max_iterations - drawn));
    hyps.assign(count, Hypothesis{});
    for (auto& h : hyps) {
      // Three distinct finite points.
      const std::size_t a = draw();
      std::size_t b = draw();
      std::size_t c = draw();
      for (int retry = 0; retry < 16 && (b == a || c == a || c == b); ++retry) {
        b = b == a ? draw() : b;
        c = c == a || c == b ? draw() : c;
      }
      if (b == a || c == a || c == b)
        continue;  // (a cloud of three points drawn unluckily 16 times)
      const Eigen::Vector3d pa = in.point(a) - ref;
      const Eigen::Vector3d u = in.point(b) - ref - pa;
      const Eigen::Vector3d v = in.point(c) - ref - pa;
      const Eigen::Vector3d normal = u.cross(v);
      // Collinear (or coincident) when sin(angle(u, v)) <= 1e-6.
      if (!(normal.squaredNorm() > 1e-12 * u.squaredNorm() * v.squaredNorm()))
        continue;
      const Eigen::Vector3d nn = normal.normalized();
      h.plane = {nn.x(), nn.y(), nn.z(), -nn.dot(pa)};
      h.valid = true;
    }
    // Threads are spawned per batch: worth it only for a batch of real work (scoring on every
    // point), not for 16 hypotheses on 4,096 points (benchmarks/README.md, "lab notes").
    const int score_threads =
        static_cast<double>(count) * static_cast<double>(scored) >= parallel_min_work
            ? p.num_threads
            : 1;
    for_each_block(count, 1, score_threads, [&](std::size_t first, std::size_t last, std::size_t) {
      for (std::size_t i = first; i < last; ++i) {
        if (hyps[i].valid)
          hyps[i].score = score(hyps[i].plane);
      }
    });
    for (std::size_t i = 0; i < count; ++i) {
      ++drawn;
      const Hypothesis& h = hyps[i];
      if (h.valid) {
        any_valid = true;
        const bool best = top.empty() || h.score > top.front().score;
        // Insert keeping `top` sorted by score, descending, earlier first on ties.
        auto at = std::find_if(top.begin(), top.end(),
                               [&](const Hypothesis& t) { return h.score > t.score; });
        if (static_cast<std::size_t>(at - top.begin()) < keep) {
          top.insert(at, h);
          if (top.size() > keep)
            top.pop_back();
        }
        if (best) {
          const double w = static_cast<double>(h.score) / static_cast<double>(scored);
          const double w3 = w * w * w;
          needed = w3 >= 1.0   ? 1.0
                   : w3 <= 0.0 ? static_cast<double>(p.max_iterations)
                               : std::min(static_cast<double>(p.max_iterations),
                                          std::ceil(log_fail / std::log1p(-w3)));
        }
      }
      if (static_cast<double>(drawn) >= needed)
        break;
    }
  }
  fit.iterations = drawn;
  const double thr = p.distance_threshold;
  if (!any_valid) {
    std::size_t bad = 0;
    for (std::size_t k = 0; k < n; ++k)
      bad += is_finite_point(in.point(k)) ? 0 : 1;
    fit.skipped_nonfinite = bad;
    fit.status = Status::degenerate;
    return fit;
  }
  // 3. Least squares. A plane fit to the points within a threshold of a noisy 3-point plane
  //    is tilted towards it (the slab cuts the set askew); refitting converges. So each of
  //    the best hypotheses is first refit on the scoring points until its set stops growing
  //    (cheap); then one pass over every point counts each candidate's consensus and sums its
  //    moments, the largest consensus wins, and its PCA over all those points is the plane
  //    (refit again on all points while that grows the set, up to `refinements`).
  std::vector<std::pair<Eigen::Vector4d, std::size_t>> candidates;  // plane, scoring count
  const auto subset_moments = [&](const Eigen::Vector4d& c) {
    PlaneMoments sm;
    for (std::size_t i = 0; i < m; i += plane_chunk) {
      chunk_moments(std::span<const Eigen::Vector4d>(&c, 1), 1, f4{} + fthr, sx.data() + i,
                    sy.data() + i, sz.data() + i, &sm);
    }
    return sm;
  };
  for (const auto& h : top) {
    Eigen::Vector4d c = h.plane;
    std::size_t c_count = h.score;
    if (p.refinements > 0 && !all) {
      PlaneMoments sm = subset_moments(c);
      for (int r = 0; r < 10; ++r) {
        Eigen::Vector4d refit;
        if (!pca_plane(sm, Eigen::Vector3d::Zero(), refit))
          break;
        const PlaneMoments next = subset_moments(refit);
        if (r > 0 && next.count <= c_count)
          break;  // the first refit is always taken, further ones while they grow the set
        c = refit;
        c_count = next.count;
        sm = next;
      }
    }
    candidates.push_back({c, c_count});
  }
  // The candidate best on the scoring points first: it gets its moments in the counting pass
  // (the others only a count; moments follow if one of them wins on all points). Their
  // order is sorted, not they: std::stable_sort's buffer ignores a Vector4d's alignment,
  // which AVX code (-march=native) needs.
  std::vector<std::size_t> order(candidates.size());
  for (std::size_t i = 0; i < order.size(); ++i)
    order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
    return candidates[x].second > candidates[y].second;
  });
  // Candidates that converged to the same plane (within 2 deg and half the threshold at
  // ref) are counted once.
  std::vector<Eigen::Vector4d> planes;
  for (const std::size_t i : order) {
    const auto& c = candidates[i];
    const bool seen = std::any_of(planes.begin(), planes.end(), [&](const Eigen::Vector4d& q) {
      const double cosine = c.first.head<3>().dot(q.head<3>());
      const double offset = cosine >= 0.0 ? c.first[3] - q[3] : c.first[3] + q[3];
      return std::abs(cosine) > std::cos(2.0 * std::numbers::pi / 180.0) &&
             std::abs(offset) < 0.5 * thr;
    });
    if (!seen)
      planes.push_back(c.first);
  }
  const auto verified =
      plane_moments(in, ref, std::span<const Eigen::Vector4d>(planes), thr, p.num_threads, 1);
  std::size_t best = 0;
  for (std::size_t h = 1; h < planes.size(); ++h) {
    if (verified[h].count > verified[best].count)
      best = h;
  }
  Eigen::Vector4d plane = planes[best];
  PlaneMoments mo = best == 0 ? verified[0]
                              : plane_moments(in, ref, std::span<const Eigen::Vector4d>(&plane, 1),
                                              thr, p.num_threads)[0];
  for (int r = 0; r < p.refinements; ++r) {
    Eigen::Vector4d refit;
    if (!pca_plane(mo, Eigen::Vector3d::Zero(), refit))
      break;
    if (r + 1 == p.refinements) {
      plane = refit;  // the last refit is taken as it is
      break;
    }
    const PlaneMoments next =
        plane_moments(in, ref, std::span<const Eigen::Vector4d>(&refit, 1), thr, p.num_threads)[0];
    if (r > 0 && next.count <= mo.count)
      break;
    plane = refit;
    mo = next;
  }
  // 4. The inliers of the reported plane.
  const Eigen::Vector3d normal = plane.head<3>();
  fit.plane = oriented_plane(normal, ref - normal * plane[3]);
  double sum_d2 = 0.0;
  plane_collect(in, ref, plane, thr, p.num_threads, fit.inliers, sum_d2, fit.skipped_nonfinite,
                rest);
  if (!in.indices.empty() && !std::is_sorted(fit.inliers.begin(), fit.inliers.end()))
    std::sort(fit.inliers.begin(), fit.inliers.end());
  fit.rms_distance =
      fit.inliers.empty() ? 0.0 : std::sqrt(sum_d2 / static_cast<double>(fit.inliers.size()));
  fit.status = Status::ok;
  return fit;
}

}  // namespace detail

template <point_cloud Cloud>
PlaneFit fit_plane_ransac(const Cloud& cloud, const PlaneRansacParams& params) {
  params.validate();
  const std::size_t n = point_count(cloud);
  if (n > std::numeric_limits<std::uint32_t>::max()) {
    throw std::invalid_argument(
        "fit_plane_ransac: clouds of more than 2^32 - 1 points are not supported");
  }
  return detail::plane_ransac(detail::PlaneInput<Cloud>{cloud, {}, n}, params);
}

template <point_cloud Cloud>
PlaneFit fit_plane_ransac(const Cloud& cloud, std::span<const std::uint32_t> indices,
                          const PlaneRansacParams& params) {
  params.validate();
  const std::size_t n = point_count(cloud);
  for (const std::uint32_t i : indices) {
    if (i >= n) {
      throw std::invalid_argument("fit_plane_ransac: index " + std::to_string(i) +
                                  " is out of range for a cloud of " + std::to_string(n) +
                                  " points");
    }
  }
  return detail::plane_ransac(detail::PlaneInput<Cloud>{cloud, indices, indices.size()}, params);
}

}  // namespace handpose
