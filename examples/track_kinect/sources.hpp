// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// track_kinect's depth sources: the synthetic sequences and files (PLY, PCD, depth PNG); the
// sensors are in openni.hpp and freenect.hpp.
#pragma once

#include <algorithm>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <handpose/synth.hpp>

#include "common/synthetic.hpp"
#include "io/depth.hpp"
#include "io/pcd.hpp"
#include "io/ply.hpp"
#include "track_kinect/options.hpp"

namespace track_kinect {

namespace fs = std::filesystem;
namespace ex = handpose::examples;

struct Input {
  std::vector<Eigen::Vector3f> points;  // [m] camera frame, NaN where no depth
  std::optional<hs::FrameTruth> truth;
  std::string label;              // file name, or empty
  std::optional<double> stamp_s;  // [s] the sensor's time stamp, where the source has one
  int width = 0, height = 0;      // an organised cloud's image size [px]; 0: not organised
};

class Source {
 public:
  virtual ~Source() = default;
  virtual bool next(Input& in) = 0;  // false at the end
  [[nodiscard]] virtual std::string describe() const = 0;
  [[nodiscard]] virtual io::Intrinsics intrinsics() const = 0;
  [[nodiscard]] virtual long size() const { return -1; }    // frames, -1 = unknown (live)
  [[nodiscard]] virtual long skipped() const { return 0; }  // bad files passed over
};

class SyntheticSource : public Source {
 public:
  explicit SyntheticSource(const Options& o)
      : name_(o.sequence),
        seq_(hs::make_sequence(o.sequence, {.seed = o.seed,
                                            .hand_distance = o.hand_distance,
                                            .noise_scale = o.noise_scale,
                                            .frames = o.frames})),
        seed_(o.seed) {}
  bool next(Input& in) override {
    if (i_ >= seq_.size())
      return false;
    in.points = seq_.render(i_).points;
    in.width = seq_.camera.width;
    in.height = seq_.camera.height;
    in.truth = seq_.frames[i_].truth;
    in.label.clear();
    in.stamp_s = seq_.frames[i_].time;
    ++i_;
    return true;
  }
  [[nodiscard]] std::string describe() const override {
    return "synthetic '" + name_ + "' (seed " + std::to_string(seed_) + ")";
  }
  [[nodiscard]] io::Intrinsics intrinsics() const override {
    const hs::DepthCamera cam;
    return {cam.fx, cam.fy, cam.cx, cam.cy};
  }
  [[nodiscard]] long size() const override { return static_cast<long>(seq_.size()); }

 private:
  std::string name_;
  hs::Sequence seq_;
  std::uint64_t seed_;
  std::size_t i_ = 0;
};

class FileSource : public Source {
 public:
  explicit FileSource(const Options& o)
      : kind_(o.source), depth_(o.depth), png_(o.png), skip_bad_(o.skip_bad_files) {
    const std::string ext = kind_ == "depth-png" ? ".png" : "." + kind_;
    for (const auto& p : o.paths) {
      if (fs::is_directory(p)) {
        std::vector<std::string> in_dir;
        for (const auto& e : fs::directory_iterator(p)) {
          if (e.is_regular_file() && e.path().extension() == ext)
            in_dir.push_back(e.path().string());
        }
        std::sort(in_dir.begin(), in_dir.end());
        if (in_dir.empty())
          die(p + ": no " + ext + " files in this folder", exit_io);
        files_.insert(files_.end(), in_dir.begin(), in_dir.end());
      } else if (fs::exists(p)) {
        files_.push_back(p);
      } else {
        die(p + ": no such file or folder", exit_io);
      }
    }
  }
  /// The next file that reads; a bad one ends the run, or with --skip-bad-files is named on
  /// stderr, counted and passed over.
  bool next(Input& in) override {
    while (i_ < files_.size()) {
      const std::string& f = files_[i_++];
      try {
        read(f, in);
        return true;
      } catch (const std::bad_alloc&) {
        throw;  // not the file's fault
      } catch (const std::exception& e) {
        // The readers name the file; a message that does not is given its name.
        const std::string why = e.what();
        const std::string line = why.rfind(f, 0) == 0 ? why : f + ": " + why;
        if (!skip_bad_)
          die(line, exit_io);
        std::fprintf(stderr, "track_kinect: skipped %s\n", line.c_str());
        ++skipped_;
      }
    }
    return false;
  }
  [[nodiscard]] std::string describe() const override {
    return std::to_string(files_.size()) + " " + kind_ + " file(s)";
  }
  /// The depth images' intrinsics, or the last organised PCD's recovered ones.
  [[nodiscard]] io::Intrinsics intrinsics() const override {
    return kind_ == "pcd" ? k_ : depth_.intrinsics;
  }
  [[nodiscard]] long size() const override { return static_cast<long>(files_.size()); }
  [[nodiscard]] long skipped() const override { return skipped_; }

 private:
  /// Reads file `f` into `in`; throws naming it when it cannot.
  void read(const std::string& f, Input& in) {
    in.truth.reset();
    in.stamp_s.reset();  // files carry no clock
    in.label = fs::path(f).filename().string();
    in.width = in.height = 0;
    if (kind_ == "ply") {
      in.points = io::read_ply(f);
    } else if (kind_ == "pcd") {
      io::Pcd pcd = io::read_pcd(f);
      // An organised PCD is an image: its intrinsics come from where its points lie.
      if (const auto k = io::organised_intrinsics(pcd.points, pcd.width, pcd.height)) {
        k_ = *k;
        in.width = static_cast<int>(pcd.width);
        in.height = static_cast<int>(pcd.height);
      }
      in.points = std::move(pcd.points);
    } else {
      auto cloud = io::depth_to_cloud(io::read_png(f, png_), depth_, f);
      in.points = std::move(cloud.points);
      in.width = cloud.width;
      in.height = cloud.height;
    }
  }

  std::string kind_;
  io::DepthParams depth_;
  io::PngLimits png_;
  bool skip_bad_ = false;
  long skipped_ = 0;
  io::Intrinsics k_;
  std::vector<std::string> files_;
  std::size_t i_ = 0;
};

}  // namespace track_kinect
