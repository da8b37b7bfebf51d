// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

/// Module header: the point_cloud concept, the CloudTraits customisation point and the
/// built-in zero-copy adaptors (Eigen 3xN and Nx3, vectors of Eigen 3/4-vectors, ranges of
/// xyz structs such as pcl::PointXYZ, raw strided buffers, organised and subset views) and
/// voxel downsampling.
#include <handpose/cloud/concept.hpp>
#include <handpose/cloud/eigen.hpp>
#include <handpose/cloud/strided_points.hpp>
#include <handpose/cloud/views.hpp>
#include <handpose/cloud/voxel.hpp>
#include <handpose/cloud/xyz_struct.hpp>
