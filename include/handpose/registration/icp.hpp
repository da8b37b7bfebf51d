// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <stdexcept>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <handpose/cloud/concept.hpp>
#include <handpose/core/status.hpp>
#include <handpose/detail/math.hpp>
#include <handpose/search/nn_grid.hpp>
#include <handpose/detail/parallel.hpp>
#include <handpose/registration/rigid.hpp>
#include <handpose/search/kdtree.hpp>

namespace handpose {

/// Parameters of point-to-point ICP. Defaults are the paper's (30 iterations, 1e-5) with a
/// stopping rule that also watches the pose (see icp()).
struct IcpParams {
  int max_iterations = 30;  ///< closed-form updates at most (paper: 30)
  /// Stop when the relative change of the RMSE falls below this and the pose has stopped
  /// moving (see motion_tolerance). 0 = run every iteration.
  double tolerance = 1e-5;
  /// [m] a model point farther than this from its nearest data point has no correspondence.
  double max_correspondence_distance = std::numeric_limits<double>::infinity();
  /// Share of correspondences, the farthest ones, left out of each update (trimmed ICP).
  double trim_fraction = 0.0;
  /// [m] bound on how far any model point may still move when convergence is declared.
  double motion_tolerance = 1e-5;
  /// Extrapolate along runs of aligned steps (Besl & McKay's accelerated ICP), keeping only
  /// extrapolations that lower the error. Off by default: plain ICP, as in the paper.
  bool acceleration = false;
  /// 0 = all cores; the result does not depend on it. Models under 16,384 points run on the
  /// calling thread (spawning threads per pass would cost more than it saves).
  int num_threads = 1;

  void validate() const {
    if (max_iterations < 0)
      throw std::invalid_argument("IcpParams: max_iterations must be >= 0");
    if (!(tolerance >= 0.0))
      throw std::invalid_argument("IcpParams: tolerance must be >= 0");
    if (!(max_correspondence_distance > 0.0)) {
      throw std::invalid_argument("IcpParams: max_correspondence_distance must be > 0");
    }
    if (!(trim_fraction >= 0.0 && trim_fraction < 1.0)) {
      throw std::invalid_argument("IcpParams: trim_fraction must be in [0, 1)");
    }
    if (!(motion_tolerance >= 0.0)) {
      throw std::invalid_argument("IcpParams: motion_tolerance must be >= 0");
    }
    if (num_threads < 0)
      throw std::invalid_argument("IcpParams: num_threads must be >= 0");
  }
};

/// Result of icp() and stochastic_icp().
struct IcpResult {
  Eigen::Isometry3d T_target_source = Eigen::Isometry3d::Identity();  ///< model -> data
  double rmse = std::numeric_limits<double>::infinity();              ///< [m] at T_target_source
  double fitness = 0.0;    ///< share of finite model points with a correspondence at the end
  int iterations = 0;      ///< closed-form updates applied
  bool converged = false;  ///< the stopping rule fired before max_iterations
  Status status = Status::too_few_points;
  std::size_t correspondences = 0;    ///< model points with a correspondence at the end
  std::size_t skipped_nonfinite = 0;  ///< non-finite model points
  int best_restart = -1;              ///< stochastic_icp: the restart that was refined
  [[nodiscard]] bool ok() const noexcept { return status == Status::ok; }
};

namespace detail {

/// The finite points of a model, centred on their centroid, in double.
struct ModelPoints {
  std::vector<Eigen::Vector3d> local;  ///< point - centroid
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  double radius = 0.0;  ///< max |local|
  std::size_t skipped_nonfinite = 0;

  template <point_cloud Cloud>
  static ModelPoints from(const Cloud& cloud) {
    ModelPoints m;
    m.assign(cloud);
    return m;
  }

  /// Fills from `cloud`, reusing this object's memory.
  template <point_cloud Cloud>
  void assign(const Cloud& cloud) {
    const std::size_t n = point_count(cloud);
    local.clear();
    local.reserve(n);
    skipped_nonfinite = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d p = point3d(cloud, i);
      if (is_finite_point(p)) {
        local.push_back(p);
      } else {
        ++skipped_nonfinite;
      }
    }
    sort_spatially();
    recentre();
  }

  /// Orders the points along a Morton (Z-order) curve, so that consecutive correspondence
  /// queries touch neighbouring grid cells (cache locality); the order of the sums is the
  /// only thing it changes in the result.
  void sort_spatially() {
    if (local.size() < 2)
      return;
    Eigen::AlignedBox3d box;
    for (const auto& p : local)
      box.extend(p);
    const Eigen::Vector3d lo = box.min(), hi = box.max();
    const Eigen::Vector3d scale =
        1023.0 * (hi - lo).cwiseMax(Eigen::Vector3d::Constant(1e-12)).cwiseInverse();
    const auto spread = [](std::uint32_t v) {  // 10 bits -> every third bit of 30
      std::uint64_t x = v & 0x3ffu;
      x = (x | (x << 16)) & 0x30000ffull;
      x = (x | (x << 8)) & 0x300f00full;
      x = (x | (x << 4)) & 0x30c30c3ull;
      x = (x | (x << 2)) & 0x9249249ull;
      return x;
    };
    auto& keys = keys_;
    keys.resize(local.size());
    for (std::size_t i = 0; i < local.size(); ++i) {
      const Eigen::Vector3d c = (local[i] - lo).cwiseProduct(scale);
      keys[i] = {spread(static_cast<std::uint32_t>(c.x())) |
                     (spread(static_cast<std::uint32_t>(c.y())) << 1) |
                     (spread(static_cast<std::uint32_t>(c.z())) << 2),
                 static_cast<std::uint32_t>(i)};
    }
    std::sort(keys.begin(), keys.end());  // ties by original index: deterministic
    sorted_.resize(local.size());
    for (std::size_t i = 0; i < keys.size(); ++i)
      sorted_[i] = local[keys[i].second];
    local.swap(sorted_);
  }

 private:
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keys_;  // sort scratch
  std::vector<Eigen::Vector3d> sorted_;

 public:
  /// Every stride-th point (a deterministic subsample for coarse restarts).
  [[nodiscard]] ModelPoints every(std::size_t stride) const {
    ModelPoints m;
    m.local.reserve(local.size() / stride + 1);
    for (std::size_t i = 0; i < local.size(); i += stride)
      m.local.push_back(local[i] + centroid);
    m.recentre();
    return m;
  }

  void recentre() {
    centroid.setZero();
    for (const auto& p : local)
      centroid += p;
    if (!local.empty())
      centroid /= static_cast<double>(local.size());
    radius = 0.0;
    for (auto& p : local) {
      p -= centroid;
      radius = std::max(radius, p.norm());
    }
  }
};

/// Per-call scratch of the correspondence step (reused across iterations and restarts).
struct IcpWorkspace {
  std::vector<NnGrid::Point> match;  // current correspondence (grid-local) per model point
  std::vector<float> d2;             // its squared distance; +inf = none
  std::vector<std::uint8_t> changed;
  std::vector<float> sorted;  // for trimming
  void reset(std::size_t n) {
    match.assign(n, NnGrid::Point{0.0f, 0.0f, 0.0f, std::numeric_limits<std::uint32_t>::max()});
    d2.assign(n, std::numeric_limits<float>::infinity());
    changed.assign(n, 0);
  }
};

/// The grid the last IcpEngine that ended on this thread left, for the next one to build into.
inline NnGrid& spare_grid() {
  thread_local NnGrid grid;
  return grid;
}

/// The model copy and workspace icp() reuses on this thread.
struct IcpScratch {
  ModelPoints model;
  IcpWorkspace ws;
};
inline IcpScratch& icp_scratch() {
  thread_local IcpScratch scratch;
  return scratch;
}

/// Largest displacement of any model point between two poses: 2 sin(angle/2) radius plus the
/// centroid's displacement.
[[nodiscard]] inline double pose_motion(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b,
                                        const ModelPoints& m) {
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
                                         const ModelPoints& m) {
  const Eigen::AngleAxisd dR(b.linear() * a.linear().transpose());
  Vector6 v;
  v.head<3>() = (std::max(m.radius, 1e-9) * dR.angle()) * dR.axis();
  v.tail<3>() = b * m.centroid - a * m.centroid;
  return v;
}

/// The pose a moved by `factor` times a step_vector: the centroid moves factor times as far,
/// and the rotation about it is factor times as large.
[[nodiscard]] inline Eigen::Isometry3d extrapolate(const Eigen::Isometry3d& a, const Vector6& step,
                                                   double factor, const ModelPoints& m) {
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

/// ICP against one target: the kd-tree plus a voxel grid built once per target and shared by
/// every run (restarts, templates). Each query is exact: it starts from the previous
/// correspondence moved with the model as an upper bound, scans only the grid cells that bound
/// reaches, and asks the kd-tree (with the same bound) when the ball is too wide.
template <point_cloud Data>
class IcpEngine {
 public:
  explicit IcpEngine(const KdTree<Data>& tree) : tree_(&tree), grid_(std::move(spare_grid())) {
    grid_.build(tree.cloud(), tree.indices());
  }
  // The grid goes back to this thread's spare for the next engine to build into (on some
  // machines a fresh page costs more than the scans that use it), unless it is large.
  ~IcpEngine() {
    if (grid_.capacity_bytes() <= max_spare_bytes)
      spare_grid() = std::move(grid_);
  }
  IcpEngine(const IcpEngine&) = delete;
  IcpEngine& operator=(const IcpEngine&) = delete;

  /// Far queries go to the kd-tree sooner: for callers that will need its index anyway (the
  /// random restarts of stochastic ICP start far from the data).
  void prefer_tree_for_far_points() { seed_ring_ = 1; }
  [[nodiscard]] Eigen::Vector3d data_centroid() const {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const std::uint32_t id : tree_->indices())
      c += point3d(tree_->cloud(), id);
    return tree_->empty() ? c : Eigen::Vector3d(c / static_cast<double>(tree_->indexed_count()));
  }

  /// Whether a target point lies within r [m] of p (compared in float, grid-local).
  [[nodiscard]] bool any_within(const Eigen::Vector3d& p, double r) const {
    const Eigen::Vector3d l = p - grid_.origin();
    const NnGrid::Query q{static_cast<float>(l.x()), static_cast<float>(l.y()),
                          static_cast<float>(l.z())};
    const float bound = static_cast<float>(r * r);
    float best_d2 = std::nextafter(bound, std::numeric_limits<float>::infinity());
    NnGrid::Point best{0.0f, 0.0f, 0.0f, none};
    if (grid_.nearest_within(q, best_d2, best, seed_ring_) == NnGrid::Outcome::too_wide)
      return tree_->nearest(p, r).has_value();
    return best.id != none;
  }

  /// Runs ICP of `model` from `initial`. `ws` is scratch, reset here.
  IcpResult run(const ModelPoints& model, const Eigen::Isometry3d& initial, const IcpParams& p,
                IcpWorkspace& ws) const {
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
    ThreadTeam team(n >= parallel_min_points ? worker_count(p.num_threads) : 1);
    Eigen::Isometry3d T = initial;
    double previous_rmse = std::numeric_limits<double>::quiet_NaN();
    double previous_motion = std::numeric_limits<double>::infinity();
    double motion = std::numeric_limits<double>::infinity();
    // Acceleration state: the plain step the last extrapolation started from, its score, the
    // direction of the previous plain step and how many steps in a row shared it.
    Eigen::Isometry3d plain = initial;
    double base_score = std::numeric_limits<double>::infinity();
    bool extrapolated = false;
    Vector6 previous_step = Vector6::Zero();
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
          correspond(A * model.local[i] + b, max_d2, i, ws.match[seed], ws);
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
        motion = pose_motion(result.T_target_source, plain, model);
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
      RigidMoments m;
      for (std::size_t i = 0; i < n; ++i) {
        if (ws.d2[i] <= keep_d2) {
          const auto& q = ws.match[i];
          m.add(model.local[i], Eigen::Vector3d(q.x, q.y, q.z));
        }
      }
      const RigidFit fit = solve_rigid(m, Scaling::none);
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
        // steps. When two plain steps in a row point the same way (within accel_alignment in
        // the 6-D space of centroid motion and rotation times the model radius), extrapolate
        // along the step by a factor that doubles each time (2, 4, ... 64), in the spirit of
        // Besl & McKay's accelerated ICP; the next pass checks the score and falls back to the
        // plain step if it got worse.
        const Vector6 step = step_vector(T, next, model);
        const double norms = step.norm() * previous_step.norm();
        const bool aligned =
            norms > 0.0 && step.dot(previous_step) > std::cos(accel_alignment) * norms;
        previous_step = step;
        streak = aligned ? std::min(streak + 1, 5) : 0;
        if (streak > 0) {
          plain = next;
          base_score = score;
          extrapolated = true;
          next = extrapolate(T, step, static_cast<double>(1 << streak), model);
        }
      }
      previous_motion = motion;
      motion = pose_motion(T, next, model);
      T = next;
      ++result.iterations;
    }
    return result;
  }

 private:
  static constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();

  // `hint` is the point's previous match, or a neighbour's; either only bounds the search.
  void correspond(const Eigen::Vector3d& q_local, float max_d2, std::size_t i, NnGrid::Point hint,
                  IcpWorkspace& ws) const {
    const NnGrid::Query q{static_cast<float>(q_local.x()), static_cast<float>(q_local.y()),
                          static_cast<float>(q_local.z())};
    NnGrid::Point best = hint;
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
    if (grid_.nearest_within(q, best_d2, best, seed_ring_) == NnGrid::Outcome::too_wide) {
      const Eigen::Vector3d world = q_local + grid_.origin();
      const auto hit = std::isfinite(before)
                           ? tree_->nearest(world, std::sqrt(static_cast<double>(before)))
                           : tree_->nearest(world);
      if (hit && (!have || static_cast<float>(hit->squared_distance) < before)) {
        const Eigen::Vector3d local = point3d(tree_->cloud(), hit->index) - grid_.origin();
        best = NnGrid::Point{static_cast<float>(local.x()), static_cast<float>(local.y()),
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

  static constexpr std::size_t max_spare_bytes = std::size_t{64}
                                                 << 20;  // a grid over about 400k target points
  static constexpr std::size_t parallel_min_points = 2048;

  const KdTree<Data>* tree_;
  NnGrid grid_;
  int seed_ring_ = 4;
};

}  // namespace detail

/// Point-to-point ICP (Besl & McKay 1992), the paper's standard_ICP: each model point pairs
/// with its nearest data point, the closed-form rigid step (estimate_rigid) is applied, until
/// max_iterations or convergence.
///
/// @param model    template points [m] in the model frame; non-finite points are skipped
/// @param data     kd-tree over the data cloud (the cluster to register onto)
/// @param initial  T_target_source to start from (maps model points into the data frame)
/// @return  T_target_source, and at that pose: rmse over the correspondences, fitness (share
///          of finite model points with a correspondence within max_correspondence_distance).
///          Status::too_few_points (fewer than 3 model points or correspondences; the last
///          pose is kept), Status::degenerate (a collinear model: the rotation is undetermined).
/// @note    Convergence: the correspondences repeat (a fixed point: every further update
///          reproduces the pose), or the RMSE changes by less than `tolerance` (relative) while
///          no model point could move more than `motion_tolerance` in the iterations left at
///          the speed of the last two steps. So a converged result is, within motion_tolerance,
///          the pose that running on to max_iterations would reach. Point-to-point ICP creeps on
///          smooth surfaces, with the error nearly flat: the error alone would stop it early.
/// @note    Exact nearest neighbours (not approximate); O(iterations * n log m). Threads split
///          the correspondence search into fixed blocks: identical results for every count.
/// @note    Memory: the search grid, the model copy and the per-point state are kept per thread
///          between calls (the grid up to 64 MB, about 400k target points), so calls frame after
///          frame allocate nothing.
/// @code
///   const handpose::KdTree tree(scene);
///   const auto r = handpose::icp(model, tree, {.max_correspondence_distance = 0.05});
///   if (r.ok() && r.converged) use(r.T_target_source);
/// @endcode
template <point_cloud Model, point_cloud Data>
[[nodiscard]] IcpResult icp(const Model& model, const KdTree<Data>& data,
                            const IcpParams& params = {},
                            const Eigen::Isometry3d& initial = Eigen::Isometry3d::Identity()) {
  params.validate();
  const detail::IcpEngine<Data> engine(data);
  auto& scratch = detail::icp_scratch();
  scratch.model.assign(model);
  return engine.run(scratch.model, initial, params, scratch.ws);
}

/// RMS distance [m] from the model, moved by T (model -> data), to its nearest data points:
/// the paper's per-template error. Non-finite model points are skipped; +infinity when there
/// are no finite model points or the tree is empty.
template <point_cloud Model, point_cloud Data>
[[nodiscard]] double rmse(const Model& model, const Eigen::Isometry3d& T,
                          const KdTree<Data>& data) {
  double sum = 0.0;
  std::size_t count = 0;
  const std::size_t n = point_count(model);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = point3d(model, i);
    if (!is_finite_point(p))
      continue;
    const auto hit = data.nearest(T * p);
    if (!hit)
      return std::numeric_limits<double>::infinity();
    sum += hit->squared_distance;
    ++count;
  }
  return count > 0 ? std::sqrt(sum / static_cast<double>(count))
                   : std::numeric_limits<double>::infinity();
}

/// The paper's template probabilities p_i = (1 / RMSE_i) / sum_j (1 / RMSE_j).
/// An RMSE of +infinity (no match) gets 0; if some RMSEs are exactly 0, those share the
/// probability equally; if every RMSE is infinite, all probabilities are 0.
/// @throws std::invalid_argument for a negative or NaN RMSE
[[nodiscard]] inline std::vector<double> model_probabilities(std::span<const double> rmses) {
  std::vector<double> p(rmses.size(), 0.0);
  std::size_t zeros = 0;
  for (const double e : rmses) {
    if (!(e >= 0.0))
      throw std::invalid_argument("model_probabilities: RMSE must be >= 0");
    if (e == 0.0)
      ++zeros;
  }
  if (zeros > 0) {
    for (std::size_t i = 0; i < rmses.size(); ++i) {
      if (rmses[i] == 0.0)
        p[i] = 1.0 / static_cast<double>(zeros);
    }
    return p;
  }
  double sum = 0.0;
  for (const double e : rmses)
    sum += 1.0 / e;  // 1 / inf = 0
  if (!(sum > 0.0))
    return p;
  for (std::size_t i = 0; i < rmses.size(); ++i)
    p[i] = (1.0 / rmses[i]) / sum;
  return p;
}

}  // namespace handpose
