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
#include <handpose/registration/icp_steps.hpp>
#include <handpose/registration/rigid.hpp>
#include <handpose/search/kdtree.hpp>
#include <handpose/search/nn_grid.hpp>

namespace handpose {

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
    if (!initial.matrix().allFinite()) {
      result.status = Status::degenerate;  // no pose to start from
      return result;
    }
    ws.reset(n);
    const double max_d = p.max_correspondence_distance;
    const float max_d2 = std::isfinite(max_d) ? static_cast<float>(max_d * max_d * (1.0 + 1e-6))
                                              : std::numeric_limits<float>::infinity();
    // The helper threads are made once for the run and sleep between passes (threads spawned
    // per pass cost more than they save); a model of a few blocks runs on this thread. The
    // result is the same for every thread count.
    detail::ThreadTeam team(n >= parallel_min_points ? detail::worker_count(p.num_threads) : 1);
    Eigen::Isometry3d T = initial;
    detail::IcpProgress progress;
    detail::IcpAcceleration accel(initial);
    for (int pass = 0;; ++pass) {
      match_all(team, model, T, max_d2, ring, ws);
      const detail::PassScore s = detail::score_pass(ws, max_d2, max_d);
      if (accel.extrapolated && !(s.score <= accel.base_score)) {
        // The extrapolated pose is worse than where the plain step started: take the plain
        // step instead (ICP's monotone decrease is kept) and look again.
        accel.extrapolated = false;
        accel.streak = 0;
        progress.motion = detail::pose_motion(result.T_target_source, accel.plain, model);
        T = accel.plain;
        progress.reverted = true;
        --pass;
        continue;
      }
      accel.extrapolated = false;
      result.T_target_source = T;
      result.correspondences = s.count;
      result.fitness = static_cast<double>(s.count) / static_cast<double>(n);
      result.rmse = s.count > 0 ? std::sqrt(s.sum_d2 / static_cast<double>(s.count))
                                : std::numeric_limits<double>::infinity();
      if (s.count < 3) {
        result.status = Status::too_few_points;
        return result;
      }
      if (!std::isfinite(result.rmse)) {
        result.status = Status::degenerate;  // the pose took the model out of float's range
        return result;
      }
      result.status = Status::ok;
      if (pass == p.max_iterations)
        break;
      if (progress.converged(p, pass, s.any_changed, accel.streak, result.rmse)) {
        result.converged = true;
        break;
      }
      progress.previous_rmse = result.rmse;
      progress.reverted = false;
      const RigidFit fit =
          detail::fit_matches(model, ws, detail::trimmed_bound(ws, max_d2, p.trim_fraction));
      if (!fit.ok()) {
        result.status = fit.status;
        return result;
      }
      Eigen::Isometry3d next = Eigen::Isometry3d::Identity();
      next.linear() = fit.T_target_source.linear();
      next.translation() =
          fit.T_target_source.translation() + grid_.origin() - next.linear() * model.centroid;
      if (p.acceleration)
        next = accel.step(T, next, s.score, model);
      progress.previous_motion = progress.motion;
      progress.motion = detail::pose_motion(T, next, model);
      T = next;
      ++result.iterations;
    }
    return result;
  }

 private:
  static constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();

  /// Every model point's correspondence at pose T, in parallel over fixed blocks (per-point
  /// outputs only).
  void match_all(detail::ThreadTeam& team, const IcpModel& model, const Eigen::Isometry3d& T,
                 float max_d2, int ring, IcpWorkspace& ws) const {
    const Eigen::Matrix3d A = T.linear();
    const Eigen::Vector3d b = T * model.centroid - grid_.origin();
    const std::size_t n = model.local.size();
    team.for_each_block(n, 512, [&](std::size_t first, std::size_t last, std::size_t) {
      for (std::size_t i = first; i < last; ++i) {
        // A point with no match of its own borrows its predecessor's (points are in Morton
        // order, so it is a near one): any real point bounds the search.
        const std::size_t seed = i > first && ws.match[i].id == none ? i - 1 : i;
        correspond(A * model.local[i] + b, max_d2, i, ws.match[seed], ring, ws);
      }
    });
  }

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
  static constexpr int grid_ring = 4, tree_ring = 2;

  const KdTree<Data>* tree_;
  detail::NnGrid grid_;
};

}  // namespace handpose
