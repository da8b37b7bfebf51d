// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// ICP against one target: the prepared target, reused across templates, restarts and runs.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <handpose/cloud/concept.hpp>
#include <handpose/core/status.hpp>
#include <handpose/detail/math.hpp>
#include <handpose/detail/parallel.hpp>
#include <handpose/registration/icp_model.hpp>
#include <handpose/registration/icp_params.hpp>
#include <handpose/registration/rigid.hpp>
#include <handpose/search/kdtree.hpp>
#include <handpose/search/nn_grid.hpp>

namespace handpose {

/// A run's scratch: the correspondence state per model point, reused across iterations, runs
/// and restarts (one per thread).
struct IcpWorkspace {
  std::vector<detail::NnGrid::Point> match;  // current correspondence (grid-local) per model point
  std::vector<float> d2;             // its squared distance; +inf = none
  std::vector<std::uint8_t> changed;
  std::vector<float> sorted;  // for trimming
  void reset(std::size_t n) {
    match.assign(n, detail::NnGrid::Point{0.0f, 0.0f, 0.0f, std::numeric_limits<std::uint32_t>::max()});
    d2.assign(n, std::numeric_limits<float>::infinity());
    changed.assign(n, 0);
  }
};

/// Memory an IcpTarget builds its search grid into: take it back from a target with
/// IcpTarget::release() and hand it to the next one, so that targets made frame after frame
/// allocate only when a cloud outgrows it.
struct IcpTargetMemory {
  detail::NnGrid grid;  ///< the grid's buffers
};

/// Where the correspondence search of a run starts for a point far from its last match.
enum class FarQueries : std::uint8_t {
  grid,  ///< the grid's rings first (tracking: points stay near their matches)
  tree,  ///< the kd-tree sooner (random restarts start far from the data)
};

namespace detail {

/// Largest displacement of any model point between two poses: 2 sin(angle/2) radius plus the
/// centroid's displacement.
[[nodiscard]] inline double pose_motion(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b,
                                        const IcpModel& m) {
  const double angle = rotation_angle(b.linear() * a.linear().transpose());
  return 2.0 * std::sin(0.5 * angle) * m.radius + (b * m.centroid - a * m.centroid).norm();
}

using Vector6 = Eigen::Matrix<double, 6, 1>;

// Acceleration: steps count as aligned within 40 deg (Besl & McKay use 10 deg), and the factor
// doubles up to 2^6; why 40: benchmarks/README.md ("lab notes", stochastic_success).
inline constexpr double accel_alignment = 0.6981;  // [rad]
inline constexpr int accel_max_doublings = 6;

/// A pose step a -> b as (radius * rotation vector, centroid displacement), both in metres.
[[nodiscard]] inline Vector6 step_vector(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b,
                                         const IcpModel& m) {
  const Eigen::AngleAxisd dR(b.linear() * a.linear().transpose());
  Vector6 v;
  v.head<3>() = (std::max(m.radius, 1e-9) * dR.angle()) * dR.axis();
  v.tail<3>() = b * m.centroid - a * m.centroid;
  return v;
}

/// The pose a moved by `factor` times a step_vector: the centroid moves factor times as far,
/// and the rotation about it is factor times as large.
[[nodiscard]] inline Eigen::Isometry3d extrapolate(const Eigen::Isometry3d& a, const Vector6& step,
                                                   double factor, const IcpModel& m) {
  const Eigen::Vector3d w = step.head<3>() * (factor / std::max(m.radius, 1e-9));
  const double angle = w.norm();
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = (angle > 0.0 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix()
                              : Eigen::Matrix3d::Identity()) *
                 a.linear();
  const Eigen::Vector3d c = a * m.centroid + factor * step.tail<3>();
  out.translation() = c - out.linear() * m.centroid;
  return out;
}

}  // namespace detail

/// ICP against one target: the kd-tree plus a voxel grid, built once per target and shared by
/// every run on it (templates, restarts, frames of tracking). Each query is exact: it starts
/// from the previous correspondence moved with the model as an upper bound, scans only the
/// grid cells that bound reaches, and asks the kd-tree (with the same bound) when the ball is
/// too wide. Runs only read the target, so threads may share one, each with its own
/// IcpWorkspace.
/// @code
///   const handpose::KdTree tree(cluster);
///   const handpose::IcpTarget target(tree);          // once per cluster
///   handpose::IcpWorkspace ws;                       // once per thread, reused
///   for (const auto& t : templates)                  // IcpModel: once per template
///     results.push_back(target.align(t.model, start, {.max_iterations = 30}, ws));
/// @endcode
template <point_cloud Data>
class IcpTarget {
 public:
  /// Builds the grid over the tree's points into `memory` (reused; see IcpTargetMemory). The
  /// tree (and its cloud) must outlive the target.
  explicit IcpTarget(const KdTree<Data>& tree, IcpTargetMemory memory = {})
      : tree_(&tree), grid_(std::move(memory.grid)) {
    grid_.build(tree.cloud(), tree.indices());
  }
  IcpTarget(const IcpTarget&) = delete;
  IcpTarget& operator=(const IcpTarget&) = delete;
  IcpTarget(IcpTarget&&) noexcept = default;
  IcpTarget& operator=(IcpTarget&&) noexcept = default;

  /// The grid's memory, for the next target to build into; this target is empty after.
  [[nodiscard]] IcpTargetMemory release() && {
    IcpTargetMemory m;
    m.grid = std::move(grid_);
    return m;
  }

  [[nodiscard]] const KdTree<Data>& tree() const noexcept { return *tree_; }
  /// [m] the centroid of the tree's points (zero when it is empty)
  [[nodiscard]] Eigen::Vector3d data_centroid() const {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const std::uint32_t id : tree_->indices())
      c += point3d(tree_->cloud(), id);
    return tree_->empty() ? c : Eigen::Vector3d(c / static_cast<double>(tree_->indexed_count()));
  }

  /// Whether a target point lies within r [m] of p (compared in float, grid-local).
  [[nodiscard]] bool any_within(const Eigen::Vector3d& p, double r) const {
    const Eigen::Vector3d l = p - grid_.origin();
    const detail::NnGrid::Query q{static_cast<float>(l.x()), static_cast<float>(l.y()),
                          static_cast<float>(l.z())};
    const float bound = static_cast<float>(r * r);
    float best_d2 = std::nextafter(bound, std::numeric_limits<float>::infinity());
    detail::NnGrid::Point best{0.0f, 0.0f, 0.0f, none};
    if (grid_.nearest_within(q, best_d2, best, grid_ring) == detail::NnGrid::Outcome::too_wide)
      return tree_->nearest(p, r).has_value();
    return best.id != none;
  }

  /// ICP of `model` from `initial` (T_target_source), as icp() describes; `ws` is this
  /// thread's scratch, reset here. Parameters are not validated here (icp() does).
  [[nodiscard]] IcpResult align(const IcpModel& model, const Eigen::Isometry3d& initial,
                                const IcpParams& p, IcpWorkspace& ws,
                                FarQueries far = FarQueries::grid) const {
    const int ring = far == FarQueries::tree ? tree_ring : grid_ring;
    IcpResult result;
    result.T_target_source = initial;
    result.skipped_nonfinite = model.skipped_nonfinite;
    const std::size_t n = model.local.size();
    if (n < 3 || tree_->indexed_count() < 3)
      return result;  // too_few_points
    ws.reset(n);
    const double max_d = p.max_correspondence_distance;
    const float max_d2 = std::isfinite(max_d) ? static_cast<float>(max_d * max_d * (1.0 + 1e-6))
                                              : std::numeric_limits<float>::infinity();
    // The helper threads are made once for the run and sleep between passes (threads spawned
    // per pass cost more than they save); a model of a few blocks runs on this thread. The
    // result is the same for every thread count.
    detail::ThreadTeam team(n >= parallel_min_points ? detail::worker_count(p.num_threads) : 1);
    Eigen::Isometry3d T = initial;
    double previous_rmse = std::numeric_limits<double>::quiet_NaN();
    double previous_motion = std::numeric_limits<double>::infinity();
    double motion = std::numeric_limits<double>::infinity();
    // Acceleration state: the plain step the last extrapolation started from, its score, the
    // direction of the previous plain step and how many steps in a row shared it.
    Eigen::Isometry3d plain = initial;
    double base_score = std::numeric_limits<double>::infinity();
    bool extrapolated = false;
    detail::Vector6 previous_step = detail::Vector6::Zero();
    int streak = 0;
    bool reverted = false;  // the last pass looked at a rejected pose, not at T's parent
    for (int pass = 0;; ++pass) {
      // 1. Correspondences at T (in parallel over fixed blocks; per-point outputs only).
      const Eigen::Matrix3d A = T.linear();
      const Eigen::Vector3d b = T * model.centroid - grid_.origin();
      team.for_each_block(n, 512, [&](std::size_t first, std::size_t last, std::size_t) {
        for (std::size_t i = first; i < last; ++i) {
          // A point with no match of its own borrows its predecessor's (points are in Morton
          // order, so it is a near one): any real point bounds the search.
          const std::size_t seed = i > first && ws.match[i].id == none ? i - 1 : i;
          correspond(A * model.local[i] + b, max_d2, i, ws.match[seed], ring, ws);
        }
      });
      std::size_t count = 0;
      double sum_d2 = 0.0;
      bool any_changed = false;
      for (std::size_t i = 0; i < n; ++i) {
        if (ws.d2[i] <= max_d2) {
          ++count;
          sum_d2 += static_cast<double>(ws.d2[i]);
        }
        any_changed = any_changed || ws.changed[i] != 0;
      }
      // Truncated mean square: a point without a correspondence counts at the maximum.
      const double score =
          std::isfinite(max_d)
              ? (sum_d2 + static_cast<double>(n - count) * max_d * max_d) / static_cast<double>(n)
              : sum_d2 / static_cast<double>(n);
      if (extrapolated && !(score <= base_score)) {
        // The extrapolated pose is worse than where the plain step started: take the plain
        // step instead (ICP's monotone decrease is kept) and look again.
        extrapolated = false;
        streak = 0;
        motion = detail::pose_motion(result.T_target_source, plain, model);
        T = plain;
        reverted = true;
        --pass;
        continue;
      }
      extrapolated = false;
      result.T_target_source = T;
      result.correspondences = count;
      result.fitness = static_cast<double>(count) / static_cast<double>(n);
      result.rmse = count > 0 ? std::sqrt(sum_d2 / static_cast<double>(count))
                              : std::numeric_limits<double>::infinity();
      if (count < 3) {
        result.status = Status::too_few_points;
        return result;
      }
      result.status = Status::ok;
      if (pass == p.max_iterations)
        break;
      if (p.tolerance > 0.0 && pass > 0) {
        if (!any_changed && streak == 0 && !reverted) {  // same pairs, plain step: fixed point
          result.converged = true;
          break;
        }
        // The pose must not be able to move more than motion_tolerance in the iterations
        // left at its recent speed (the larger of the last two steps: steps are not monotone).
        const double change = std::abs(previous_rmse - result.rmse);
        const double speed = std::max(motion, previous_motion);
        const double left = static_cast<double>(p.max_iterations - pass);
        if (change <= p.tolerance * result.rmse && speed * left <= p.motion_tolerance) {
          result.converged = true;
          break;
        }
      }
      previous_rmse = result.rmse;
      reverted = false;
      // 2. Closed-form update on the (trimmed) correspondences.
      float keep_d2 = max_d2;
      if (p.trim_fraction > 0.0) {
        ws.sorted.clear();
        for (std::size_t i = 0; i < n; ++i) {
          if (ws.d2[i] <= max_d2)
            ws.sorted.push_back(ws.d2[i]);
        }
        const auto keep = static_cast<std::size_t>(
            std::ceil((1.0 - p.trim_fraction) * static_cast<double>(ws.sorted.size())));
        const std::size_t kth = std::clamp<std::size_t>(keep, 3, ws.sorted.size()) - 1;
        std::nth_element(ws.sorted.begin(), ws.sorted.begin() + static_cast<std::ptrdiff_t>(kth),
                         ws.sorted.end());
        keep_d2 = ws.sorted[kth];
      }
      detail::RigidMoments m;
      for (std::size_t i = 0; i < n; ++i) {
        if (ws.d2[i] <= keep_d2) {
          const auto& q = ws.match[i];
          m.add(model.local[i], Eigen::Vector3d(q.x, q.y, q.z));
        }
      }
      const RigidFit fit = detail::solve_rigid(m, Scaling::none);
      if (!fit.ok()) {
        result.status = fit.status;
        return result;
      }
      Eigen::Isometry3d next = Eigen::Isometry3d::Identity();
      next.linear() = fit.T_target_source.linear();
      next.translation() =
          fit.T_target_source.translation() + grid_.origin() - next.linear() * model.centroid;
      if (p.acceleration) {
        // Point-to-point ICP creeps along smooth surfaces in one direction with shrinking
        // steps. When two plain steps in a row point the same way (within detail::accel_alignment in
        // the 6-D space of centroid motion and rotation times the model radius), detail::extrapolate
        // along the step by a factor that doubles each time (2, 4, ... 64), in the spirit of
        // Besl & McKay's accelerated ICP; the next pass checks the score and falls back to the
        // plain step if it got worse.
        const detail::Vector6 step = detail::step_vector(T, next, model);
        const double norms = step.norm() * previous_step.norm();
        const bool aligned =
            norms > 0.0 && step.dot(previous_step) > std::cos(detail::accel_alignment) * norms;
        previous_step = step;
        streak = aligned ? std::min(streak + 1, 5) : 0;
        if (streak > 0) {
          plain = next;
          base_score = score;
          extrapolated = true;
          next = detail::extrapolate(T, step, static_cast<double>(1 << streak), model);
        }
      }
      previous_motion = motion;
      motion = detail::pose_motion(T, next, model);
      T = next;
      ++result.iterations;
    }
    return result;
  }

 private:
  static constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();

  // `hint` is the point's previous match, or a neighbour's; either only bounds the search.
  void correspond(const Eigen::Vector3d& q_local, float max_d2, std::size_t i,
                  detail::NnGrid::Point hint, int ring, IcpWorkspace& ws) const {
    const detail::NnGrid::Query q{static_cast<float>(q_local.x()), static_cast<float>(q_local.y()),
                          static_cast<float>(q_local.z())};
    detail::NnGrid::Point best = hint;
    const std::uint32_t previous_id = ws.match[i].id;
    float best_d2 = std::numeric_limits<float>::infinity();
    if (best.id != none) {
      const float dx = best.x - q.x;
      const float dy = best.y - q.y;
      const float dz = best.z - q.z;
      best_d2 = dx * dx + dy * dy + dz * dz;
    }
    bool have = best_d2 <= max_d2;
    if (!have)
      best_d2 = max_d2;
    // The grid only accepts points strictly closer than best_d2, so the previous match (or the
    // max-distance bound) stays unless something closer exists.
    const float before = best_d2;
    if (grid_.nearest_within(q, best_d2, best, ring) == detail::NnGrid::Outcome::too_wide) {
      const Eigen::Vector3d world = q_local + grid_.origin();
      const auto hit = std::isfinite(before)
                           ? tree_->nearest(world, std::sqrt(static_cast<double>(before)))
                           : tree_->nearest(world);
      if (hit && (!have || static_cast<float>(hit->squared_distance) < before)) {
        const Eigen::Vector3d local = point3d(tree_->cloud(), hit->index) - grid_.origin();
        best = detail::NnGrid::Point{static_cast<float>(local.x()), static_cast<float>(local.y()),
                             static_cast<float>(local.z()), hit->index};
        const float dx = best.x - q.x;
        const float dy = best.y - q.y;
        const float dz = best.z - q.z;
        best_d2 = dx * dx + dy * dy + dz * dz;
        have = best_d2 <= max_d2;
      }
    } else if (best_d2 < before) {
      have = true;
    }
    if (!have) {
      ws.d2[i] = std::numeric_limits<float>::infinity();
      ws.changed[i] = previous_id != std::numeric_limits<std::uint32_t>::max() ? 1 : 0;
      ws.match[i].id = std::numeric_limits<std::uint32_t>::max();
      return;
    }
    ws.changed[i] = best.id != previous_id ? 1 : 0;
    ws.match[i] = best;
    ws.d2[i] = best_d2;
  }

  static constexpr std::size_t parallel_min_points = 2048;
  // The grid's search rings before a far query goes to the kd-tree, by FarQueries.
  static constexpr int grid_ring = 4, tree_ring = 1;

  const KdTree<Data>* tree_;
  detail::NnGrid grid_;
};

}  // namespace handpose
