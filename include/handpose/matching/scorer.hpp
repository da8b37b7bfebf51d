// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// The templates prepared for matching, and how a template's fit to a cluster is scored.

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <span>
#include <stdexcept>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <handpose/cloud/voxel.hpp>
#include <handpose/core/template_set.hpp>
#include <handpose/matching/clusters.hpp>
#include <handpose/matching/result.hpp>
#include <handpose/registration/icp.hpp>
#include <handpose/search/kdtree.hpp>

namespace handpose {

/// How a candidate template is judged.
enum class MatchScore : std::uint8_t {
  /// RMS of template -> data and data -> template distances, the data side over the cluster
  /// points within the template's reach: a compact wrong template that hides inside the data
  /// (a fist inside an open hand) leaves data uncovered. The default.
  symmetric,
  /// The paper's: the RMSE of the template's points to the data (template -> data only).
  rmse,
};

/// How templates are prepared and scored (TemplateScorer).
struct ScoreParams {
  MatchScore score = MatchScore::symmetric;  ///< what decides between candidates
  /// Templates are voxel-downsampled to at most this many points (0 = as they are).
  std::size_t model_points = 400;
  /// The data -> template term's cluster points: at most this many, at a fixed stride.
  std::size_t data_points = 800;
  /// [m] the score box's margin around the template's points
  double box_margin = 0.01;
  /// Gestures (Algorithm 2) only. The data -> template term compares the gesture templates
  /// on the same points: each counts the cluster points within the box, in the hand frame,
  /// that spans all the gesture templates across x (the hand's width) and z (the palm normal),
  /// and its own length in y (wrist to fingertips: the forearm beyond the wrist stays out).
  /// Off, each template's own box: a narrower template leaves out, uncounted, cluster points
  /// that a wider one has to cover, and wins on that alone. (In a grasping scene the object
  /// lies within that width of the hand.)
  bool shared_box = true;

  /// @throws std::invalid_argument naming the field out of its domain
  void validate() const {
    if (data_points < 1)
      throw std::invalid_argument("ScoreParams: data_points must be >= 1");
    if (!(box_margin >= 0.0) || !std::isfinite(box_margin))
      throw std::invalid_argument("ScoreParams: box_margin must be >= 0 and finite");
  }
};

/// A template prepared for matching: downsampled, its reach from its centroid.
struct PreparedTemplate {
  const Template* source = nullptr;
  std::vector<Eigen::Vector3f> cloud;                  ///< [m] model frame
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  ///< [m] model frame
  double reach = 0.0;  ///< [m] its farthest point from the centroid
  /// The score's box in the model frame: the cloud's, or wider (TemplateScorer::share_box)
  Eigen::AlignedBox3d box;
  /// Over `cloud`, in the model's frame: the score's data -> template distances are found
  /// there (rigid motions keep distances), so no tree is built per frame.
  std::unique_ptr<KdTree<std::vector<Eigen::Vector3f>>> tree;
  IcpModel model;  ///< `cloud` as ICP takes it (centred, in Morton order), made once
};

/// The set's templates prepared once, and the scores of their fits to a frame's clusters.
class TemplateScorer {
 public:
  /// Prepares every template of `set`, which must outlive the scorer.
  TemplateScorer(const TemplateSet& set, ScoreParams params) : p_(params) {
    prepared_.reserve(set.templates.size());
    for (const auto& t : set.templates) {
      prepared_.push_back(prepare(t));
      // After the move: the tree refers to the cloud where it stays (prepared_ is reserved,
      // and moving the scorer moves the vector's buffer, not its elements).
      prepared_.back().tree =
          std::make_unique<KdTree<std::vector<Eigen::Vector3f>>>(prepared_.back().cloud);
    }
  }

  [[nodiscard]] const ScoreParams& params() const noexcept { return p_; }
  [[nodiscard]] const PreparedTemplate& operator[](std::size_t tpl) const {
    return prepared_[tpl];
  }

  /// The templates `tpls` get their boxes' union across x (the hand's width) and z (the palm
  /// normal), each keeping its own length in y (wrist to fingertips), so that the score's
  /// data -> template term compares them on the same points.
  void share_box(std::span<const std::size_t> tpls) {
    Eigen::AlignedBox3d all = prepared_[tpls.front()].box;
    for (const std::size_t t : tpls)
      all.extend(prepared_[t].box);
    for (const std::size_t t : tpls) {
      auto& b = prepared_[t].box;
      b.min().x() = all.min().x();
      b.min().z() = all.min().z();
      b.max().x() = all.max().x();
      b.max().z() = all.max().z();
    }
  }

  /// Scores the registration `r` of template tpl onto cluster `cc`.
  [[nodiscard]] Candidate judge(std::size_t tpl, const ClusterCloud& cc,
                                const IcpResult& r) const {
    Candidate c;
    c.template_name = prepared_[tpl].source->name;
    c.T_camera_model = r.T_target_source;
    c.fitness = r.fitness;
    if (!r.ok())
      return c;
    c.rmse = r.rmse;
    if (p_.score == MatchScore::rmse) {
      c.score = r.rmse;
      return c;
    }
    c.score = std::sqrt((r.rmse * r.rmse + uncovered_ms(tpl, cc, r.T_target_source, true)) / 2.0);
    return c;
  }

  /// The score of an object apart from the hand, seen whole and the whole of its cluster:
  /// every cluster point counts, and a template point without a correspondence counts at
  /// `cap` [m], the correspondence bound of the ICP that placed it.
  [[nodiscard]] double whole_score(std::size_t tpl, const ClusterCloud& cc, const Candidate& c,
                                   double cap) const {
    if (!std::isfinite(c.rmse))
      return std::numeric_limits<double>::infinity();
    const double missing = c.fitness < 1.0 ? (1.0 - c.fitness) * cap * cap : 0.0;
    const double model_ms = c.fitness * c.rmse * c.rmse + missing;
    return std::sqrt((model_ms + uncovered_ms(tpl, cc, c.T_camera_model, false)) / 2.0);
  }

  /// The score's data -> template part [m^2]: the mean square distance of the cluster's
  /// points (at most data_points of them) to template tpl placed at T. `boxed`: only the
  /// points inside the template's score box count (a forearm beyond the wrist, or a
  /// neighbour, is not the template's to cover).
  [[nodiscard]] double uncovered_ms(std::size_t tpl, const ClusterCloud& cc,
                                    const Eigen::Isometry3d& T, bool boxed) const {
    const auto& pt = prepared_[tpl];
    const Eigen::Isometry3d to_model = T.inverse();
    const Eigen::Vector3d lo = pt.box.min().array() - p_.box_margin;
    const Eigen::Vector3d hi = pt.box.max().array() + p_.box_margin;
    const std::size_t stride = std::max<std::size_t>(1, cc.points.size() / p_.data_points);
    double sum = 0.0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < cc.points.size(); i += stride) {
      const Eigen::Vector3d m = to_model * cc.points[i].cast<double>();
      if (boxed && ((m.array() < lo.array()).any() || (m.array() > hi.array()).any()))
        continue;
      const auto nb = pt.tree->nearest(m);
      if (nb) {
        sum += nb->squared_distance;
        ++n;
      }
    }
    return n > 0 ? sum / static_cast<double>(n) : 0.0;
  }

 private:
  [[nodiscard]] PreparedTemplate prepare(const Template& t) const {
    PreparedTemplate pt;
    pt.source = &t;
    pt.cloud = p_.model_points > 0 ? voxel_downsample_to(t.cloud, p_.model_points) : t.cloud;
    for (const auto& q : pt.cloud)
      pt.centroid += q.cast<double>();
    pt.centroid /= static_cast<double>(pt.cloud.size());
    pt.box = Eigen::AlignedBox3d(pt.centroid);
    for (const auto& q : pt.cloud) {
      pt.reach = std::max(pt.reach, (q.cast<double>() - pt.centroid).norm());
      pt.box.extend(q.cast<double>());
    }
    pt.model.assign(pt.cloud);
    return pt;
  }

  ScoreParams p_;
  std::vector<PreparedTemplate> prepared_;
};

}  // namespace handpose
