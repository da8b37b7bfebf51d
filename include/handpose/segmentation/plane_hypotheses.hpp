// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

// The steps of fit_plane_ransac(): drawing the scoring points, drawing and scoring
// hypotheses under the adaptive bound, and refining the best by least squares.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <span>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <handpose/cloud/concept.hpp>
#include <handpose/core/random.hpp>
#include <handpose/detail/parallel.hpp>
#include <handpose/segmentation/plane_fit.hpp>
#include <handpose/segmentation/plane_kernels.hpp>

namespace handpose {

namespace detail {

/// The points hypotheses are scored on, in float relative to the fit's reference point, as
/// a structure of arrays padded with NaN (never an inlier) to whole chunks of 64.
struct ScoringPoints {
  std::vector<float> x, y, z;
  std::size_t count = 0;  ///< scoring points before the padding

  /// How many scoring points lie within thr of h (h relative to the reference point).
  [[nodiscard]] std::uint32_t consensus(const Eigen::Vector4d& h, float thr) const {
    const auto a = static_cast<float>(h[0]);
    const auto b = static_cast<float>(h[1]);
    const auto c = static_cast<float>(h[2]);
    const auto d = static_cast<float>(h[3]);
    std::uint32_t n = 0;  // an integer sum: the compiler vectorises it
    for (std::size_t i = 0; i < x.size(); ++i)
      n += std::abs(a * x[i] + b * y[i] + c * z[i] + d) <= thr ? 1u : 0u;
    return n;
  }
  /// The least-squares moments of the scoring points within thr of h.
  [[nodiscard]] PlaneMoments moments(const Eigen::Vector4d& h, float thr) const {
    PlaneMoments m;
    for (std::size_t i = 0; i < x.size(); i += plane_chunk) {
      chunk_moments(std::span<const Eigen::Vector4d>(&h, 1), 1, f4{} + thr, x.data() + i,
                    y.data() + i, z.data() + i, &m);
    }
    return m;
  }
};

/// A plane through three drawn points, relative to the reference point, and its consensus on
/// the scoring points; not valid when the points were collinear or could not be drawn distinct.
struct Hypothesis {
  Eigen::Vector4d plane;
  std::uint32_t score = 0;
  bool valid = false;
};

/// plane_ransac()'s buffers, reused from call to call.
struct PlaneScratch {
  std::vector<std::uint32_t> finite;  // the finite points, for inputs that are mostly holes
  std::vector<std::uint32_t> pick;    // the scoring points' input positions
  ScoringPoints scoring;
  std::vector<Hypothesis> batch, top;
};

/// Draws finite input points: by rejection (no copy of the cloud); once that keeps failing,
/// the finite points are indexed once and drawn from. Returns n when there is none.
template <point_cloud Cloud>
class FiniteDraw {
 public:
  FiniteDraw(const PlaneInput<Cloud>& in, Rng& rng, std::vector<std::uint32_t>& finite)
      : in_(in), rng_(rng), finite_(finite) {
    finite_.clear();
  }
  std::size_t operator()() {
    if (!counted_) {
      for (int attempt = 0; attempt < 64; ++attempt) {
        const auto k = static_cast<std::size_t>(rng_.below(in_.n));
        if (is_finite_point(in_.point(k)))
          return k;
      }
      counted_ = true;
      for (std::size_t k = 0; k < in_.n; ++k) {
        if (is_finite_point(in_.point(k)))
          finite_.push_back(static_cast<std::uint32_t>(k));
      }
    }
    return finite_.empty() ? in_.n : finite_[rng_.below(finite_.size())];
  }

 private:
  const PlaneInput<Cloud>& in_;
  Rng& rng_;
  std::vector<std::uint32_t>& finite_;
  bool counted_ = false;
};

/// Whether the input has at least three finite points (it stops at the third).
template <point_cloud Cloud>
[[nodiscard]] bool has_three_finite(const PlaneInput<Cloud>& in) {
  std::size_t c = 0;
  for (std::size_t k = 0; k < in.n && c < 3; ++k)
    c += is_finite_point(in.point(k)) ? 1 : 0;
  return c >= 3;
}

template <point_cloud Cloud>
[[nodiscard]] std::size_t count_nonfinite(const PlaneInput<Cloud>& in) {
  std::size_t bad = 0;
  for (std::size_t k = 0; k < in.n; ++k)
    bad += is_finite_point(in.point(k)) ? 0 : 1;
  return bad;
}

/// Whether hypotheses are scored on every point rather than on drawn ones.
[[nodiscard]] inline bool scores_every_point(const PlaneRansacParams& p, std::size_t n) {
  return p.scoring_points == 0 || p.scoring_points >= n;
}

/// The scoring points: every finite point, or one random point in each of `scoring_points`
/// equal runs of the input (stratified and ascending, so memory is read forwards; a hole is
/// replaced by any random finite point).
template <point_cloud Cloud>
void draw_scoring_points(const PlaneInput<Cloud>& in, const PlaneRansacParams& p,
                         const Eigen::Vector3d& ref, Rng& rng, FiniteDraw<Cloud>& draw,
                         std::vector<std::uint32_t>& pick, ScoringPoints& s) {
  const std::size_t n = in.n;
  pick.clear();
  if (scores_every_point(p, n)) {
    for (std::size_t k = 0; k < n; ++k) {
      if (is_finite_point(in.point(k)))
        pick.push_back(static_cast<std::uint32_t>(k));
    }
  } else {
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
  s.count = pick.size();
  const std::size_t padded = (pick.size() + plane_chunk - 1) / plane_chunk * plane_chunk;
  s.x.assign(padded, std::numeric_limits<float>::quiet_NaN());
  s.y.assign(padded, std::numeric_limits<float>::quiet_NaN());
  s.z.assign(padded, std::numeric_limits<float>::quiet_NaN());
  for (std::size_t i = 0; i < pick.size(); ++i) {
    const Eigen::Vector3d q = in.point(pick[i]) - ref;
    s.x[i] = static_cast<float>(q.x());
    s.y[i] = static_cast<float>(q.y());
    s.z[i] = static_cast<float>(q.z());
  }
}

/// The plane through three distinct drawn points; invalid when they are collinear (or
/// coincident: sin(angle) <= 1e-6) or a cloud of three points was drawn unluckily 16 times.
template <point_cloud Cloud>
[[nodiscard]] Hypothesis draw_hypothesis(const PlaneInput<Cloud>& in, const Eigen::Vector3d& ref,
                                         FiniteDraw<Cloud>& draw) {
  const std::size_t a = draw();
  std::size_t b = draw();
  std::size_t c = draw();
  for (int retry = 0; retry < 16 && (b == a || c == a || c == b); ++retry) {
    b = b == a ? draw() : b;
    c = c == a || c == b ? draw() : c;
  }
  if (b == a || c == a || c == b)
    return {};
  const Eigen::Vector3d pa = in.point(a) - ref;
  const Eigen::Vector3d u = in.point(b) - ref - pa;
  const Eigen::Vector3d v = in.point(c) - ref - pa;
  const Eigen::Vector3d normal = u.cross(v);
  if (!(normal.squaredNorm() > 1e-12 * u.squaredNorm() * v.squaredNorm()))
    return {};
  const Eigen::Vector3d nn = normal.normalized();
  return {{nn.x(), nn.y(), nn.z(), -nn.dot(pa)}, 0, true};
}

/// The adaptive bound on the samples: k = log(1 - confidence) / log(1 - w^3) for the best
/// inlier share w so far, at most max_iterations.
[[nodiscard]] inline double samples_needed(std::uint32_t best_score, std::size_t scored,
                                           double log_fail, int max_iterations) {
  const double w = static_cast<double>(best_score) / static_cast<double>(scored);
  const double w3 = w * w * w;
  return w3 >= 1.0 ? 1.0
         : w3 <= 0.0
             ? static_cast<double>(max_iterations)
             : std::min(static_cast<double>(max_iterations), std::ceil(log_fail / std::log1p(-w3)));
}

/// Inserts h into `top`, kept sorted by score, descending, earlier first on ties, at most
/// `keep` long.
inline void keep_top(std::vector<Hypothesis>& top, const Hypothesis& h, std::size_t keep) {
  auto at =
      std::find_if(top.begin(), top.end(), [&](const Hypothesis& t) { return h.score > t.score; });
  if (static_cast<std::size_t>(at - top.begin()) < keep) {
    top.insert(at, h);
    if (top.size() > keep)
      top.pop_back();
  }
}

/// Draws and scores hypotheses until the adaptive bound or max_iterations: drawn in order from
/// one stream, scored a batch at a time (in parallel), then walked in order for the best and
/// the stop, so the result does not depend on the thread count. Leaves the best
/// `verify_candidates` in s.top; returns the samples drawn.
template <point_cloud Cloud>
int search_hypotheses(const PlaneInput<Cloud>& in, const PlaneRansacParams& p,
                      const Eigen::Vector3d& ref, FiniteDraw<Cloud>& draw, PlaneScratch& s) {
  const std::size_t batch = 8 * worker_count(p.num_threads);
  const auto keep = static_cast<std::size_t>(p.verify_candidates);
  const auto fthr = static_cast<float>(p.distance_threshold);
  const double log_fail = std::log(1.0 - p.confidence);  // -inf for confidence 1
  double needed = static_cast<double>(p.max_iterations);
  int drawn = 0;
  s.top.clear();
  while (drawn < p.max_iterations && static_cast<double>(drawn) < needed) {
    const std::size_t count =
        std::min<std::size_t>(batch, static_cast<std::size_t>(p.max_iterations - drawn));
    s.batch.resize(count);
    for (auto& h : s.batch)
      h = draw_hypothesis(in, ref, draw);
    // Threads are spawned per batch: worth it only for a batch of real work (scoring on every
    // point), not for 16 hypotheses on 4,096 points (benchmarks/README.md, "lab notes").
    const int score_threads =
        static_cast<double>(count) * static_cast<double>(s.scoring.count) >= parallel_min_work
            ? p.num_threads
            : 1;
    for_each_block(count, 1, score_threads, [&](std::size_t first, std::size_t last, std::size_t) {
      for (std::size_t i = first; i < last; ++i) {
        if (s.batch[i].valid)
          s.batch[i].score = s.scoring.consensus(s.batch[i].plane, fthr);
      }
    });
    for (std::size_t i = 0; i < count; ++i) {
      ++drawn;
      const Hypothesis& h = s.batch[i];
      if (h.valid) {
        const bool best = s.top.empty() || h.score > s.top.front().score;
        keep_top(s.top, h, keep);
        if (best)
          needed = samples_needed(h.score, s.scoring.count, log_fail, p.max_iterations);
      }
      if (static_cast<double>(drawn) >= needed)
        break;
    }
  }
  return drawn;
}

/// A plane fit to the points within a threshold of a noisy 3-point plane is tilted towards it
/// (the slab cuts the set askew); refitting converges. Refits h on the scoring points: the
/// first refit always, further ones while they grow the set, at most 10. Returns the plane and
/// its consensus there.
[[nodiscard]] inline std::pair<Eigen::Vector4d, std::size_t> refine_on_scoring_points(
    const ScoringPoints& s, const Hypothesis& h, float thr) {
  Eigen::Vector4d c = h.plane;
  std::size_t c_count = h.score;
  PlaneMoments sm = s.moments(c, thr);
  for (int r = 0; r < 10; ++r) {
    Eigen::Vector4d refit;
    if (!pca_plane(sm, Eigen::Vector3d::Zero(), refit))
      break;
    const PlaneMoments next = s.moments(refit, thr);
    if (r > 0 && next.count <= c_count)
      break;
    c = refit;
    c_count = next.count;
    sm = next;
  }
  return {c, c_count};
}

/// The candidates in order of their consensus on the scoring points, best first, those that
/// converged to the same plane (within 2 deg and half the threshold at ref) once. Their order
/// is sorted, not they: std::stable_sort's buffer ignores a Vector4d's alignment, which AVX
/// code (-march=native) needs.
[[nodiscard]] inline std::vector<Eigen::Vector4d> distinct_planes(
    const std::vector<std::pair<Eigen::Vector4d, std::size_t>>& candidates, double thr) {
  std::vector<std::size_t> order(candidates.size());
  for (std::size_t i = 0; i < order.size(); ++i)
    order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
    return candidates[x].second > candidates[y].second;
  });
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
  return planes;
}

/// The plane of largest consensus on all points among `planes` (the first gets its moments in
/// the counting pass, the others only a count), refit by least squares on all its points: the
/// last of `refinements` refits taken as it is, earlier ones while they grow the set.
template <point_cloud Cloud>
[[nodiscard]] Eigen::Vector4d refine_on_all_points(const PlaneInput<Cloud>& in,
                                                   const Eigen::Vector3d& ref,
                                                   const std::vector<Eigen::Vector4d>& planes,
                                                   const PlaneRansacParams& p) {
  const double thr = p.distance_threshold;
  const auto moments_of = [&](const Eigen::Vector4d& h) {
    return plane_moments(in, ref, std::span<const Eigen::Vector4d>(&h, 1), thr, p.num_threads)[0];
  };
  const auto verified =
      plane_moments(in, ref, std::span<const Eigen::Vector4d>(planes), thr, p.num_threads, 1);
  std::size_t best = 0;
  for (std::size_t h = 1; h < planes.size(); ++h) {
    if (verified[h].count > verified[best].count)
      best = h;
  }
  Eigen::Vector4d plane = planes[best];
  PlaneMoments mo = best == 0 ? verified[0] : moments_of(plane);
  for (int r = 0; r < p.refinements; ++r) {
    Eigen::Vector4d refit;
    if (!pca_plane(mo, Eigen::Vector3d::Zero(), refit))
      break;
    if (r + 1 == p.refinements) {
      plane = refit;
      break;
    }
    const PlaneMoments next = moments_of(refit);
    if (r > 0 && next.count <= mo.count)
      break;
    plane = refit;
    mo = next;
  }
  return plane;
}

}  // namespace detail

}  // namespace handpose
