// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

/// Module header: fit_plane_ransac, remove_planes (background subtraction), cluster_dbscan,
/// euclidean_clusters, kmeans, and the Clustering helpers (cluster_members, index_mask).
#include <handpose/cloud.hpp>
#include <handpose/segmentation/common.hpp>
#include <handpose/segmentation/dbscan.hpp>
#include <handpose/segmentation/kmeans.hpp>
#include <handpose/segmentation/plane_ransac.hpp>
#include <handpose/segmentation/remove_planes.hpp>
