// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// PCL's side of the comparison: IterativeClosestPoint, SACSegmentation,
// EuclideanClusterExtraction, KdTreeFLANN. PCL runs these on one thread.
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/icp.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/sac_segmentation.h>

#include "compare.hpp"

namespace compare {
namespace {

using PclCloud = pcl::PointCloud<pcl::PointXYZ>;

PclCloud::Ptr to_pcl(const Cloud& c) {
  PclCloud::Ptr out(new PclCloud);
  out->reserve(c.size());
  for (const auto& p : c)
    out->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  return out;
}

class PclIcp final : public IcpSession {
 public:
  PclIcp(PclCloud::Ptr model, PclCloud::Ptr target, double max_distance)
      : model_(std::move(model)), tree_(new pcl::search::KdTree<pcl::PointXYZ>) {
    tree_->setInputCloud(target);  // built here, reused by every run
    icp_.setInputSource(model_);
    icp_.setInputTarget(target);
    icp_.setSearchMethodTarget(tree_, true);
    if (std::isfinite(max_distance))
      icp_.setMaxCorrespondenceDistance(max_distance);
    // Exactly the iterations asked for: no transformation or fitness epsilon can stop it.
    icp_.setTransformationEpsilon(-1.0);
    icp_.setEuclideanFitnessEpsilon(-1.0);
  }
  IcpOut run(const Eigen::Isometry3d& initial, int iterations, bool score) override {
    icp_.setMaximumIterations(iterations);
    PclCloud aligned;
    icp_.align(aligned, initial.matrix().cast<float>());
    IcpOut out;
    out.T.matrix() = icp_.getFinalTransformation().cast<double>();
    if (score)
      out.rmse = std::sqrt(icp_.getFitnessScore());  // mean squared distance, every point
    return out;
  }

 private:
  PclCloud::Ptr model_;
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree_;
  pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp_;
};

}  // namespace

Library pcl_library() {
  Library lib;
  lib.name = "PCL";
  lib.version = PCL_VERSION_PRETTY;
  lib.icp = [](const Cloud& model, const Cloud& target, double max_distance) {
    auto m = to_pcl(model);
    auto t = to_pcl(target);
    return std::function<std::unique_ptr<IcpSession>()>([m, t, max_distance] {
      return std::unique_ptr<IcpSession>(new PclIcp(m, t, max_distance));
    });
  };
  lib.plane = [](const Cloud& cloud, double threshold, int iterations, bool adaptive) {
    auto c = to_pcl(cloud);
    return std::function<PlaneOut()>([c, threshold, iterations, adaptive] {
      pcl::SACSegmentation<pcl::PointXYZ> seg;
      seg.setModelType(pcl::SACMODEL_PLANE);
      seg.setMethodType(pcl::SAC_RANSAC);
      seg.setDistanceThreshold(threshold);
      seg.setMaxIterations(iterations);
      if (!adaptive)
        seg.setProbability(1.0);  // log(1 - p) = -inf: the adaptive bound never stops it
      seg.setInputCloud(c);
      pcl::ModelCoefficients coeffs;
      pcl::PointIndices inliers;
      seg.segment(inliers, coeffs);
      PlaneOut out;
      if (coeffs.values.size() == 4)
        out.plane =
            Eigen::Vector4d(coeffs.values[0], coeffs.values[1], coeffs.values[2], coeffs.values[3]);
      out.inliers = inliers.indices.size();
      return out;
    });
  };
  lib.euclidean = [](const Cloud& cloud, double eps, std::size_t min_points) {
    auto c = to_pcl(cloud);
    return std::function<std::vector<int>()>([c, eps, min_points] {
      pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
      tree->setInputCloud(c);
      pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
      ec.setClusterTolerance(eps);
      ec.setMinClusterSize(static_cast<int>(min_points));
      ec.setMaxClusterSize(std::numeric_limits<int>::max());
      ec.setSearchMethod(tree);
      ec.setInputCloud(c);
      std::vector<pcl::PointIndices> clusters;
      ec.extract(clusters);
      std::vector<int> labels(c->size(), -1);
      for (std::size_t k = 0; k < clusters.size(); ++k) {
        for (const int i : clusters[k].indices)
          labels[static_cast<std::size_t>(i)] = static_cast<int>(k);
      }
      return labels;
    });
  };
  lib.kd_build = [](const Cloud& data) {
    auto d = to_pcl(data);
    return std::function<double()>([d] {
      pcl::KdTreeFLANN<pcl::PointXYZ> tree;
      tree.setInputCloud(d);
      return 0.0;
    });
  };
  lib.kd_query = [](const Cloud& data, const Cloud& queries) {
    auto d = to_pcl(data);
    auto tree = std::make_shared<pcl::KdTreeFLANN<pcl::PointXYZ>>();
    tree->setInputCloud(d);
    auto q = to_pcl(queries);
    return std::function<double()>([tree, q] {
      std::vector<int> idx(1);
      std::vector<float> d2(1);
      double sum = 0.0;
      for (const auto& p : *q) {
        if (tree->nearestKSearch(p, 1, idx, d2) == 1)
          sum += d2[0];
      }
      return sum;
    });
  };
  lib.set_threads = [](int) {};
  return lib;
}

}  // namespace compare
