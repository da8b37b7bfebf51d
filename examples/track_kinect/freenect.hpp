// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// track_kinect's Kinect v1 through libfreenect: a connected sensor, or a fakenect dump replayed
// by Debian's fakenect library.
#pragma once

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "io/fakenect.hpp"
#include "track_kinect/failure.hpp"
#include "track_kinect/recorders.hpp"
#include "track_kinect/sources.hpp"

#if HANDPOSE_HAVE_FREENECT
#include <libfreenect.h>
#endif

namespace track_kinect {

#if HANDPOSE_HAVE_FREENECT
/// A Kinect v1 through libfreenect's callback API, depth in the raw 11-bit mode (the one mode
/// fakenect replays) converted by KinectDisparity, with the Kinect v1's intrinsics unless
/// given. Under fakenect (FAKENECT_PATH set) each line of the dump is checked before fakenect
/// reads it, and the dump's end is the end of the stream.
class FreenectSource : public Source {
 public:
  /// Opens device `index`; returns nullptr with `why` set when there is none.
  static std::unique_ptr<FreenectSource> open(int index, const std::optional<io::Intrinsics>& k,
                                              std::string& why) {
    auto s = std::unique_ptr<FreenectSource>(new FreenectSource());
    if (const char* dump = std::getenv("FAKENECT_PATH")) {
      try {
        s->index_.emplace(dump);
        s->truths_ = read_truths(fs::path(dump) / truth_file_name);
      } catch (const std::exception& e) {
        why = e.what();
        return nullptr;
      }
      s->name_ = std::string("fakenect dump ") + dump;
    }
    if (freenect_init(&s->ctx_, nullptr) < 0) {
      s->ctx_ = nullptr;
      why = "libfreenect did not start (no USB access?)";
      return nullptr;
    }
    freenect_set_log_level(s->ctx_, FREENECT_LOG_FATAL);
    freenect_select_subdevices(s->ctx_, FREENECT_DEVICE_CAMERA);
    const int n = freenect_num_devices(s->ctx_);
    if (n <= index) {
      why = n <= 0 ? "no Kinect v1 found by libfreenect"
                   : "no Kinect v1 number " + std::to_string(index) + " (libfreenect found " +
                         std::to_string(n) + ")";
      return nullptr;
    }
    if (freenect_open_device(s->ctx_, &s->dev_, index) < 0) {
      s->dev_ = nullptr;
      why = "cannot open Kinect v1 number " + std::to_string(index) +
            " (permissions? Debian's libfreenect0.5 installs a udev rule for the plugdev group)";
      return nullptr;
    }
    freenect_set_user(s->dev_, s.get());
    freenect_set_depth_callback(s->dev_, &FreenectSource::on_depth);
    if (freenect_set_depth_mode(s->dev_, freenect_find_depth_mode(FREENECT_RESOLUTION_MEDIUM,
                                                                  FREENECT_DEPTH_11BIT)) < 0 ||
        freenect_start_depth(s->dev_) < 0) {
      why = "Kinect v1 number " + std::to_string(index) + ": no depth stream";
      return nullptr;
    }
    s->started_ = true;
    if (s->name_.empty())
      s->name_ = "Kinect v1 number " + std::to_string(index) + " (libfreenect)";
    const hs::DepthCamera kinect;  // the Kinect v1's depth camera
    s->k_ = k ? *k : io::Intrinsics{kinect.fx, kinect.fy, kinect.cx, kinect.cy};
    return s;
  }
  ~FreenectSource() override {
    if (started_)
      freenect_stop_depth(dev_);
    if (dev_ != nullptr)
      freenect_close_device(dev_);
    if (ctx_ != nullptr)
      freenect_shutdown(ctx_);
  }

  /// The next depth frame. A sensor that stops sending frames (unplugged) is a Failure.
  bool next(Input& in) override {
    got_ = false;
    const auto since = std::chrono::steady_clock::now();
    while (!got_) {
      if (index_) {
        // fakenect reads one index line per call: the same line, checked first.
        std::optional<io::FakenectEntry> e;
        try {
          e = index_->next();
        } catch (const std::exception& ex) {
          die(ex.what(), exit_io);
        }
        if (!e)
          return false;
      }
      timeval wait{1, 0};
      if (freenect_process_events_timeout(ctx_, &wait) < 0)
        die(name_ + ": the depth stream stopped after " + std::to_string(frames_) +
                " frame(s) (unplugged?)",
            exit_io);
      if (!got_ && std::chrono::steady_clock::now() - since > std::chrono::seconds(5))
        die(name_ + ": no depth frame for 5 s after " + std::to_string(frames_) + " frame(s)",
            exit_io);
    }
    if (depth_of_.empty()) {  // the depth of every raw reading, once
      depth_of_.resize(std::size_t{1} << 16);
      for (std::size_t r = 0; r < depth_of_.size(); ++r)
        depth_of_[r] = disparity_.metres(static_cast<std::uint16_t>(r));
    }
    in.points.resize(raw_.size());
    for (int v = 0; v < io::kinect_height; ++v) {
      for (int u = 0; u < io::kinect_width; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * io::kinect_width + u;
        const double z = depth_of_[raw_[i]];
        in.points[i] =
            Eigen::Vector3f(static_cast<float>((u - k_.cx) * z / k_.fx),
                            static_cast<float>((v - k_.cy) * z / k_.fy), static_cast<float>(z));
      }
    }
    in.width = io::kinect_width;
    in.height = io::kinect_height;
    in.label.clear();
    in.truth.reset();
    if (static_cast<std::size_t>(frames_) < truths_.size())
      in.truth = truths_[static_cast<std::size_t>(frames_)];
    // The 60 MHz clock from the first frame, across its 32-bit wrap.
    if (frames_ > 0)
      ticks_ += static_cast<std::uint32_t>(stamp_ - last_stamp_);
    last_stamp_ = stamp_;
    in.stamp_s = static_cast<double>(ticks_) / io::kinect_clock_hz;
    ++frames_;
    return true;
  }
  [[nodiscard]] std::string describe() const override { return name_; }
  [[nodiscard]] io::Intrinsics intrinsics() const override { return k_; }
  /// The last frame's raw readings (what --record-fakenect saves unchanged).
  [[nodiscard]] const std::vector<std::uint16_t>& raw() const noexcept { return raw_; }

 private:
  FreenectSource() = default;
  static void on_depth(freenect_device* dev, void* depth, std::uint32_t stamp) {
    auto* self = static_cast<FreenectSource*>(freenect_get_user(dev));
    const auto* d = static_cast<const std::uint16_t*>(depth);
    self->raw_.assign(d, d + static_cast<std::size_t>(io::kinect_width) * io::kinect_height);
    self->stamp_ = stamp;
    self->got_ = true;
  }

  freenect_context* ctx_ = nullptr;
  freenect_device* dev_ = nullptr;
  bool started_ = false, got_ = false;
  std::optional<io::FakenectIndex> index_;
  std::vector<hs::FrameTruth> truths_;
  std::vector<std::uint16_t> raw_;
  std::uint32_t stamp_ = 0, last_stamp_ = 0;
  std::uint64_t ticks_ = 0;
  long frames_ = 0;
  io::KinectDisparity disparity_;
  std::vector<double> depth_of_;  ///< [m] per raw reading (NaN: none)
  io::Intrinsics k_{};
  std::string name_;
};
#endif

}  // namespace track_kinect
