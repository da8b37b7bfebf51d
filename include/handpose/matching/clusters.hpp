// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// The frame's clusters as matching sees them, and which of them holds the hand.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <handpose/cloud/concept.hpp>
#include <handpose/matching/geodesic.hpp>
#include <handpose/registration/icp_target.hpp>
#include <handpose/search/kdtree.hpp>
#include <handpose/segmentation/common.hpp>

namespace handpose {

/// Which clusters can be a hand or an object, and where a new hand search starts.
struct ClusterParams {
  std::size_t min_points = 100;  ///< smaller clusters are noise
  double max_extent = 0.7;       ///< [m] a hand with its forearm fits; a wall does not
  /// A new hand search starts on the cluster nearest the camera among those holding at least
  /// this share of the largest one's points (a hand held out in front of a body, as in the NYU
  /// frames, where no background plane is left to remove); 1 = always the largest.
  double hand_share = 0.25;
  /// [m] With no background removed (PoseMatcher::update's `background_removed`), a cluster
  /// wider than this is no hand but may hold one before a body at its depth (a sensor close to
  /// a person, as the SR305 frames): a new hand search takes its fronts instead. 0 = never.
  /// (With a wall removed, a hand's cluster with its forearm is often wider.)
  double crop_extent = 0.45;
  double crop_radius = 0.15;  ///< [m] a front: the points within this of its centre point
  /// A wide cluster also gets a second front, around its end farthest from its centre along
  /// its surface (the fingertips of an arm held out sideways, or reaching down from above),
  /// when that lies beyond crop_radius from the first; a new search runs on both.
  bool crop_geodesic = true;
  double geodesic_cell = 0.02;  ///< [m] the geodesic front's voxels
  double geodesic_link = 2.0;   ///< voxels within this many cells are linked
  /// [m] A cluster of fewer than min_points points with a point within this of a larger
  /// cluster's joins it (the nearest such): a finger the clustering split off the hand at a
  /// depth gap (a curled finger seen past the hand's edge) is the hand's data, which its
  /// templates show. 0 = never.
  double fragment_reach = 0.06;
  /// [m] a template point placed within this of a cluster's point lies on that cluster
  double hold_distance = 0.02;
  std::size_t hold_samples = 64;  ///< template points tested for it
  double hold_share = 0.25;       ///< a cluster holds a template that has this share on it

  /// @throws std::invalid_argument naming the field out of its domain
  void validate() const {
    const auto check = [](bool ok, const char* what) {
      if (!ok)
        throw std::invalid_argument(std::string("ClusterParams: ") + what);
    };
    check(max_extent > 0.0, "max_extent must be > 0");
    check(hand_share > 0.0 && hand_share <= 1.0, "hand_share must be in (0, 1]");
    check(crop_extent >= 0.0, "crop_extent must be >= 0");
    check(crop_radius > 0.0, "crop_radius must be > 0");
    check(geodesic_cell > 0.0 && std::isfinite(geodesic_cell), "geodesic_cell must be > 0");
    check(geodesic_link > 0.0 && std::isfinite(geodesic_link), "geodesic_link must be > 0");
    check(fragment_reach >= 0.0 && std::isfinite(fragment_reach),
          "fragment_reach must be >= 0 and finite");
    check(hold_distance > 0.0 && std::isfinite(hold_distance), "hold_distance must be > 0");
    check(hold_samples >= 1, "hold_samples must be >= 1");
    check(hold_share > 0.0 && hold_share <= 1.0, "hold_share must be in (0, 1]");
  }
};

/// A cluster's points, copied out of the frame, with its search structures.
struct ClusterCloud {
  int id = -1;         ///< its label in the frame's Clustering
  bool front = false;  ///< a front of a wider cluster of the same id (ClusterParams::crop_extent)
  std::vector<Eigen::Vector3f> points;                 ///< [m] camera frame
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  ///< [m]
  double extent = 0.0;  ///< [m] the longest side of its axis-aligned box
  std::unique_ptr<KdTree<std::vector<Eigen::Vector3f>>> tree;
  /// ICP's target over the tree, shared by every ICP run, search and placement test on this
  /// cluster in the frame.
  std::optional<IcpTarget<std::vector<Eigen::Vector3f>>> target;

  /// Sets centroid and extent from the points (at least one).
  void measure() {
    Eigen::AlignedBox3d box;
    centroid.setZero();
    for (const auto& q : points) {
      centroid += q.cast<double>();
      box.extend(q.cast<double>());
    }
    centroid /= static_cast<double>(points.size());
    extent = box.sizes().maxCoeff();
  }
};

/// The clusters of one frame that can be a hand or an object (ClusterParams), and on a frame
/// with no background removed, the fronts of the wider ones. Its buffers are reused frame
/// after frame.
class FrameClusters {
 public:
  explicit FrameClusters(ClusterParams params = {}) : p_(params) {}

  /// Takes the clusters of cloud[indices] (Clustering labels, one per entry of `indices`;
  /// indices empty = the whole cloud). `crop`: a cluster wider than crop_extent may be a
  /// person with the hand held before them, so its front nearest the camera is added.
  template <point_cloud Cloud>
  void gather(const Cloud& cloud, std::span<const std::uint32_t> indices, const Clustering& c,
              bool crop) {
    recycle();
    crop_ = crop;
    if (c.cluster_count > 0)
      collect(cloud, indices, c);
    cluster_count_ = clusters_.size();
    geodesic_done_ = !crop_ || !p_.crop_geodesic;
    if (crop_) {
      clusters_.reserve(3 * cluster_count_);  // room for the fronts: the trees' clouds stay
      for (std::size_t l = 0; l < cluster_count_; ++l) {
        if (clusters_[l].extent > p_.crop_extent)
          add_front(l, nearest_to_camera(clusters_[l].points));
      }
    }
    for (auto& cc : clusters_)
      build_search(cc);
  }

  /// Once a frame, before its first new search: each wide cluster's second front, around the
  /// end farthest from its centre along its surface (crop_geodesic), when that lies beyond
  /// crop_radius from its first front.
  void add_geodesic_fronts() {
    if (geodesic_done_)
      return;
    geodesic_done_ = true;
    const std::size_t before = clusters_.size();
    for (std::size_t l = 0; l < cluster_count_; ++l) {
      const auto& c = clusters_[l];
      if (c.extent <= p_.crop_extent)
        continue;
      const Eigen::Vector3f end =
          detail::geodesic_extremity(c.points, c.centroid.cast<float>(), p_.geodesic_cell,
                                     p_.geodesic_link * p_.geodesic_cell);
      if ((end - nearest_to_camera(c.points)).norm() > p_.crop_radius)
        add_front(l, end);
    }
    for (std::size_t j = before; j < clusters_.size(); ++j)
      build_search(clusters_[j]);
  }

  [[nodiscard]] const ClusterParams& params() const noexcept { return p_; }
  /// Clusters and fronts.
  [[nodiscard]] std::size_t size() const noexcept { return clusters_.size(); }
  [[nodiscard]] bool empty() const noexcept { return clusters_.empty(); }
  /// The clusters without their fronts.
  [[nodiscard]] std::size_t cluster_count() const noexcept { return cluster_count_; }
  [[nodiscard]] const ClusterCloud& operator[](std::size_t k) const { return clusters_[k]; }
  [[nodiscard]] const ClusterCloud& at(int k) const {
    return clusters_[static_cast<std::size_t>(k)];
  }

  /// The cluster whose centroid is nearest to `at` [m], or -1 when none is within
  /// max_distance [m]; `exclude`: a cluster index not to take.
  [[nodiscard]] int nearest(const Eigen::Vector3d& at, double max_distance,
                            int exclude = -1) const {
    int best = -1;
    double bd = max_distance;
    for (std::size_t k = 0; k < clusters_.size(); ++k) {
      if (static_cast<int>(k) == exclude)
        continue;
      const double d = (clusters_[k].centroid - at).norm();
      if (d < bd) {
        bd = d;
        best = static_cast<int>(k);
      }
    }
    return best;
  }

  /// The cluster that holds `model` placed at T: the one most of its points (hold_samples of
  /// them) lie within hold_distance of; -1 when none holds hold_share of them.
  [[nodiscard]] int holding(std::span<const Eigen::Vector3f> model, const Eigen::Isometry3d& T,
                            int exclude = -1) const {
    const std::size_t stride = std::max<std::size_t>(1, model.size() / p_.hold_samples);
    int best = -1;
    std::size_t best_count = 0, samples = 0;
    for (std::size_t k = 0; k < clusters_.size(); ++k) {
      if (static_cast<int>(k) == exclude)
        continue;
      std::size_t count = 0;
      samples = 0;
      for (std::size_t i = 0; i < model.size(); i += stride, ++samples) {
        if (clusters_[k].target->any_within(T * model[i].cast<double>(), p_.hold_distance))
          ++count;
      }
      if (count > best_count) {
        best_count = count;
        best = static_cast<int>(k);
      }
    }
    return static_cast<double>(best_count) >= p_.hold_share * static_cast<double>(samples) &&
                   samples > 0
               ? best
               : -1;
  }

  /// The cluster a new hand search starts on: the one nearest the camera (by its centroid)
  /// among those with at least hand_share of the largest's points; ties and share 1:
  /// the largest. A cluster wider than crop_extent on a crop frame is not a hand: its fronts
  /// stand in for it. -1 when there is none.
  [[nodiscard]] int search_start(int exclude = -1) const {
    const auto eligible = [&](std::size_t k) {
      return static_cast<int>(k) != exclude && !(crop_ && clusters_[k].extent > p_.crop_extent);
    };
    std::size_t largest = 0;
    for (std::size_t k = 0; k < clusters_.size(); ++k) {
      if (eligible(k))
        largest = std::max(largest, clusters_[k].points.size());
    }
    const double floor = p_.hand_share * static_cast<double>(largest);
    int best = -1;
    for (std::size_t k = 0; k < clusters_.size(); ++k) {
      const auto& c = clusters_[k];
      if (!eligible(k) || static_cast<double>(c.points.size()) < floor)
        continue;
      if (best < 0 || nearer_start(c, at(best)))
        best = static_cast<int>(k);
    }
    return best;
  }

  /// The index of the cluster (not a front) with Clustering id `id`, or -1.
  [[nodiscard]] int index_of(int id) const {
    for (std::size_t k = 0; k < clusters_.size(); ++k) {
      if (clusters_[k].id == id)
        return static_cast<int>(k);
    }
    return -1;
  }

  /// The point least deep (nearest the camera along its axis) of at least one point.
  [[nodiscard]] static Eigen::Vector3f nearest_to_camera(const std::vector<Eigen::Vector3f>& ps) {
    Eigen::Vector3f front = ps.front();
    for (const auto& q : ps) {
      if (q.z() < front.z())
        front = q;
    }
    return front;
  }

 private:
  // Whether c is a better start than b (search_start).
  [[nodiscard]] bool nearer_start(const ClusterCloud& c, const ClusterCloud& b) const {
    if (p_.hand_share >= 1.0)
      return c.points.size() > b.points.size();
    const double dc = c.centroid.norm(), db = b.centroid.norm();
    return dc < db || (dc == db && c.points.size() > b.points.size());
  }

  // The last frame's point buffers and target grids are kept for this one's clusters (a
  // fresh page costs more than the copy into it).
  void recycle() {
    for (auto& cc : clusters_) {
      spare_points_.push_back(std::move(cc.points));
      if (cc.target)
        spare_targets_.push_back(std::move(*cc.target).release());
    }
    clusters_.clear();
    cluster_count_ = 0;
  }

  // The cluster's kd-tree and ICP target (its points no longer move).
  void build_search(ClusterCloud& cc) {
    cc.tree = std::make_unique<KdTree<std::vector<Eigen::Vector3f>>>(cc.points);
    IcpTargetMemory memory;
    if (!spare_targets_.empty()) {
      memory = std::move(spare_targets_.back());
      spare_targets_.pop_back();
    }
    cc.target.emplace(*cc.tree, std::move(memory));
  }

  // An empty point buffer, one of the last frame's when there is one.
  [[nodiscard]] std::vector<Eigen::Vector3f> spare_points() {
    std::vector<Eigen::Vector3f> v;
    if (!spare_points_.empty()) {
      v = std::move(spare_points_.back());
      spare_points_.pop_back();
      v.clear();
    }
    return v;
  }

  // The clusters of at least min_points and at most max_extent, in label order, each with
  // the fragments that join it (fragment_reach).
  template <point_cloud Cloud>
  void collect(const Cloud& cloud, std::span<const std::uint32_t> indices, const Clustering& c) {
    all_.clear();
    all_.resize(static_cast<std::size_t>(c.cluster_count));
    wanted_.assign(all_.size(), 0);
    for (std::size_t l = 0; l < all_.size() && l < c.sizes.size(); ++l) {
      if (c.sizes[l] < p_.min_points && !(p_.fragment_reach > 0.0))
        continue;
      wanted_[l] = 1;
      all_[l].points = spare_points();
      all_[l].points.reserve(c.sizes[l]);
    }
    for (std::size_t k = 0; k < c.labels.size(); ++k) {
      const std::int32_t l = c.labels[k];
      if (l < 0 || wanted_[static_cast<std::size_t>(l)] == 0)
        continue;
      const std::size_t i = indices.empty() ? k : indices[k];
      all_[static_cast<std::size_t>(l)].points.push_back(point3d(cloud, i).template cast<float>());
    }
    for (std::size_t l = 0; l < all_.size(); ++l) {
      auto& cc = all_[l];
      cc.id = static_cast<int>(l);
      if (cc.points.size() < p_.min_points)
        continue;
      cc.measure();
      if (cc.extent > p_.max_extent) {
        spare_points_.push_back(std::move(cc.points));  // too wide (a wall), its buffer kept
        continue;
      }
      clusters_.push_back(std::move(cc));
    }
    join_fragments();
  }

  // Each fragment (a cluster of fewer than min_points) with a point within fragment_reach of
  // a kept cluster's (or of a fragment that joined it before, in label order) joins the
  // nearest one; the others are left out.
  void join_fragments() {
    const std::size_t kept = clusters_.size();
    boxes_.resize(kept);
    for (std::size_t k = 0; k < kept; ++k) {
      boxes_[k].setEmpty();
      for (const auto& q : clusters_[k].points)
        boxes_[k].extend(q);
    }
    bool joined = false;
    for (auto& f : all_) {
      if (f.points.empty() || f.points.size() >= p_.min_points)
        continue;
      const int k = nearest_cluster(f.points, kept);
      if (k >= 0) {
        auto& to = clusters_[static_cast<std::size_t>(k)].points;
        to.insert(to.end(), f.points.begin(), f.points.end());
        for (const auto& q : f.points)
          boxes_[static_cast<std::size_t>(k)].extend(q);
        joined = true;
      }
      spare_points_.push_back(std::move(f.points));
    }
    for (std::size_t k = 0; joined && k < kept; ++k)
      clusters_[k].measure();
  }

  // The first `kept` cluster nearest to `fragment` (by their closest points), or -1 when none
  // comes within fragment_reach. Only the points of a cluster whose box meets the fragment's
  // box grown by the reach, and inside that box, are measured.
  [[nodiscard]] int nearest_cluster(const std::vector<Eigen::Vector3f>& fragment,
                                    std::size_t kept) const {
    Eigen::AlignedBox3f box;
    for (const auto& q : fragment)
      box.extend(q);
    const auto reach = static_cast<float>(p_.fragment_reach);
    box.min().array() -= reach;
    box.max().array() += reach;
    int best = -1;
    float best_d2 = reach * reach;
    for (std::size_t k = 0; k < kept; ++k) {
      if (!box.intersects(boxes_[k]))
        continue;
      for (const auto& q : clusters_[k].points) {
        if (!box.contains(q))
          continue;
        for (const auto& f : fragment) {
          const float d2 = (q - f).squaredNorm();
          if (d2 < best_d2) {
            best_d2 = d2;
            best = static_cast<int>(k);
          }
        }
      }
    }
    return best;
  }

  // Appends the front of wide cluster l around `at` (the points within crop_radius of it),
  // without its tree; nothing when it holds fewer than min_points.
  void add_front(std::size_t l, const Eigen::Vector3f& at) {
    const float r2 = static_cast<float>(p_.crop_radius * p_.crop_radius);
    ClusterCloud crop;
    crop.id = clusters_[l].id;
    crop.front = true;
    crop.points = spare_points();
    for (const auto& q : clusters_[l].points) {
      if ((q - at).squaredNorm() <= r2)
        crop.points.push_back(q);
    }
    if (crop.points.size() < p_.min_points) {
      spare_points_.push_back(std::move(crop.points));
      return;
    }
    crop.measure();
    clusters_.push_back(std::move(crop));
  }

  ClusterParams p_;
  std::vector<ClusterCloud> clusters_;
  std::vector<std::vector<Eigen::Vector3f>> spare_points_;  // buffers of past clusters
  std::vector<IcpTargetMemory> spare_targets_;              // grids of past clusters
  std::vector<std::uint8_t> wanted_;                        // collect()'s, by label
  std::vector<ClusterCloud> all_;                           // collect()'s clusters by label
  std::vector<Eigen::AlignedBox3f> boxes_;                  // join_fragments()'s, per cluster
  bool crop_ = false;              // this frame's clusters may hold a hand before a body
  std::size_t cluster_count_ = 0;  // this frame's clusters, without their fronts
  bool geodesic_done_ = true;      // this frame's geodesic fronts made (or none wanted)
};

}  // namespace handpose
