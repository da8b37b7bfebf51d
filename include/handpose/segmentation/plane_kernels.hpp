// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

// The passes of a plane fit over its input: a plane's orientation and least-squares refit
// from moments, and the vectorised kernels that count, sum and collect the points within a
// threshold of planes, 64 points at a time. fit_plane_ransac() (plane_ransac.hpp) is built on
// them.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <type_traits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <handpose/cloud/concept.hpp>
#include <handpose/detail/parallel.hpp>
#include <handpose/detail/simd.hpp>
#include <handpose/segmentation/common.hpp>

namespace handpose::detail {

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
/// One block's share of plane_collect(): the inliers and the rest it appends (to the caller's
/// vectors, or to its own when several threads collect), their squared distances, its holes.
struct CollectPart {
  std::vector<std::uint32_t> own, own_rest;
  std::vector<std::uint32_t>* out = nullptr;
  std::vector<std::uint32_t>* rest = nullptr;
  double d2 = 0.0;
  std::size_t bad = 0;
};

/// plane_collect()'s work on one chunk of 64 points: each point's side of the threshold as a
/// bit, decided in float lanes, and in double for the few within float rounding of it.
template <point_cloud Cloud>
struct CollectChunk {
  const PlaneInput<Cloud>* in;
  const Eigen::Vector3d* ref;
  const Eigen::Vector4d* h;
  double thr;
  CollectPart* part;
  f4 a, b, c, d, t;

  /// |v| by clearing the sign bit.
  static f4 abs4(f4 v) { return reinterpret_cast<f4>(reinterpret_cast<i4>(v) & 0x7fffffff); }
  /// Bit l of the result: lane l of m is set.
  static std::uint64_t bits4(i4 m) {
    const i4 b = m & i4{1, 2, 4, 8};
    return static_cast<std::uint64_t>(b[0] | b[1] | b[2] | b[3]);
  }

  void operator()(std::size_t c0, std::size_t len, const float* X, const float* Y, const float* Z) {
    std::uint64_t in_bits = 0, rest_bits = 0;  // bit j: point j is an inlier / finite off
    f4 d2v{};
    const bool near = mark_sides(len, X, Y, Z, in_bits, rest_bits, d2v);
    const auto id = [&](std::size_t j) { return in->id(c0 + j); };
    if (!near) [[likely]] {
      part->d2 += f4_sum(d2v);
    } else {
      part->d2 += settle_near_threshold(c0, len, X, Y, Z, in_bits, rest_bits);
    }
    append_bits(*part->out, in_bits, id);
    if (part->rest != nullptr)
      append_bits(*part->rest, rest_bits, id);
  }
  void finish() {}

 private:
  /// One vectorised pass: each point's side as bits, the inliers' squared distances in d2v,
  /// the holes counted; true when some point lies within float rounding of the threshold
  /// (about 1e-7 of the coordinates).
  bool mark_sides(std::size_t len, const float* X, const float* Y, const float* Z,
                  std::uint64_t& in_bits, std::uint64_t& rest_bits, f4& d2v) {
    i4 near_any{};
    i4 finite_lanes{};  // -1 per finite lane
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
    return (near_any[0] | near_any[1] | near_any[2] | near_any[3]) != 0;
  }

  /// Double decides the points within float rounding of the threshold, on the same
  /// coordinates, and gives the chunk's sum of squared inlier distances.
  double settle_near_threshold(std::size_t c0, std::size_t len, const float* X, const float* Y,
                               const float* Z, std::uint64_t& in_bits,
                               std::uint64_t& rest_bits) const {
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
    return d2;
  }
};

/// The blocks' own inliers and rest appended in block order (the input order).
inline void join_parts(const std::vector<CollectPart>& parts, std::size_t n,
                       std::vector<std::uint32_t>& inliers, std::vector<std::uint32_t>* rest) {
  std::size_t total = 0;
  for (const auto& p : parts)
    total += p.own.size();
  inliers.reserve(total);
  for (const auto& p : parts)
    inliers.insert(inliers.end(), p.own.begin(), p.own.end());
  if (rest != nullptr) {
    rest->reserve(n - total);
    for (const auto& p : parts)
      rest->insert(rest->end(), p.own_rest.begin(), p.own_rest.end());
  }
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
  std::vector<CollectPart> parts(blocks);
  inliers.clear();
  if (rest != nullptr)
    rest->clear();
  if (direct) {
    inliers.reserve(in.n);
    if (rest != nullptr)
      rest->reserve(in.n);
  }
  const auto f = [&](int i) { return f4{} + static_cast<float>(h[i]); };
  for_each_chunk(in, ref, num_threads, [&](std::size_t b, std::size_t first, std::size_t last) {
    CollectPart& part = parts[b];
    part.out = direct ? &inliers : &part.own;
    if (rest != nullptr)
      part.rest = direct ? rest : &part.own_rest;
    if (!direct) {
      part.own.reserve(last - first);
      if (rest != nullptr)
        part.own_rest.reserve(last - first);
    }
    return CollectChunk<Cloud>{&in,  &ref, &h,   thr,  &parts[b],
                               f(0), f(1), f(2), f(3), f4{} + static_cast<float>(thr)};
  });
  sum_d2 = 0.0;
  nonfinite = 0;
  if (!direct)
    join_parts(parts, in.n, inliers, rest);
  for (const auto& p : parts) {
    sum_d2 += p.d2;
    nonfinite += p.bad;
  }
}

}  // namespace handpose::detail
