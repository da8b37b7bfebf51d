// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// track_kinect's recorders of any image source: --record (an OpenNI2 recording) and
// --record-fakenect (a fakenect dump), each with a synthetic scene's truth beside it.
#pragma once

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "io/fakenect.hpp"
#include "io/oni.hpp"
#include "track_kinect/failure.hpp"
#include "track_kinect/sources.hpp"
#include "track_kinect/truth.hpp"

namespace track_kinect {

/// --record-fakenect DIR: every frame as the Kinect v1's raw readings (the depth of each
/// point, KinectDisparity), and a synthetic frame's truth beside them.
class FakenectRecorder {
 public:
  explicit FakenectRecorder(const std::string& dir)
      : writer_(dir), truth_(writer_.dir() / truth_file_name) {}
  /// @throws Failure (exit_io) for a frame that is not 640 x 480, or a write that fails
  void add(const Input& in, double time_s, const std::vector<std::uint16_t>* raw) {
    if (in.width != io::kinect_width || in.height != io::kinect_height)
      die("--record-fakenect: fakenect replays 640 x 480 depth images; this frame is " +
              (in.width > 0 ? std::to_string(in.width) + " x " + std::to_string(in.height)
                            : std::string("not an image")),
          exit_io);
    if (raw == nullptr) {
      raw_.resize(in.points.size());
      for (std::size_t i = 0; i < in.points.size(); ++i)
        raw_[i] = disparity_.raw(in.points[i].z());
      raw = &raw_;
    }
    try {
      writer_.write_depth(*raw, time_s);
    } catch (const std::exception& e) {
      die(e.what(), exit_io);
    }
    truth_.add(in.truth);
  }

 private:
  io::FakenectWriter writer_;
  TruthLog truth_;
  io::KinectDisparity disparity_;
  std::vector<std::uint16_t> raw_;
};

/// --record FILE: every frame of an image source as an OpenNI2 recording, depth in
/// millimetres, the source's focal lengths as its field of view (OpenNI2 keeps no principal
/// point: a replay takes the image's centre unless given --intrinsics).
class OniRecorder {
 public:
  explicit OniRecorder(fs::path file) : file_(std::move(file)), truth_(oni_truth_path(file_)) {}
  /// @throws Failure (exit_io) for a frame that is not an image, or a write that fails
  void add(const Input& in, double time_s, const io::Intrinsics& k) {
    if (in.width <= 0)
      die("--record: an OpenNI2 recording holds depth images; this frame is a cloud", exit_io);
    mm_.resize(in.points.size());
    for (std::size_t i = 0; i < in.points.size(); ++i) {
      const double z_mm = std::round(1000.0 * in.points[i].z());
      mm_[i] = z_mm >= 1.0 && z_mm <= 65535.0 ? static_cast<std::uint16_t>(z_mm) : 0;
    }
    try {
      if (!writer_)
        writer_.emplace(file_, in.width, in.height, k.fx, k.fy);
      writer_->write_depth(mm_, time_s);
    } catch (const std::exception& e) {
      die(e.what(), exit_io);
    }
    truth_.add(in.truth);
  }

 private:
  fs::path file_;
  std::optional<io::OniWriter> writer_;
  TruthLog truth_;
  std::vector<std::uint16_t> mm_;  ///< [mm] the frame's depths, 0: none
};

}  // namespace track_kinect
