// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// track_kinect's OpenNI2 source: a live device, or a .oni recording played frame by frame.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "io/oni.hpp"
#include "track_kinect/failure.hpp"
#include "track_kinect/sources.hpp"
#include "track_kinect/truth.hpp"

#if HANDPOSE_HAVE_OPENNI2
#include <OpenNI.h>
#endif

namespace track_kinect {

#if HANDPOSE_HAVE_OPENNI2
// OpenNI2's last error on one line (it comes with tabs and newlines).
inline std::string oni_error() {
  std::string out;
  for (const char* c = openni::OpenNI::getExtendedError(); *c != '\0'; ++c) {
    const bool space = *c == '\n' || *c == '\t' || *c == '\r' || *c == ' ';
    if (!space)
      out += *c;
    else if (!out.empty() && out.back() != ' ')
      out += ' ';
  }
  while (!out.empty() && out.back() == ' ')
    out.pop_back();
  return out;
}

// OpenNI2: a live device or a .oni file, depth in millimetres, 0 = no depth. A recording's
// records are walked first (io::scan_oni): it plays its whole frames, then what is wrong with
// it ends the run, where OpenNI2's player would wait for ever.
class OpenNiSource : public Source {
 public:
  /// Opens the device (uri empty = any) or file, with intrinsics `k` or else those of the
  /// stream's field of view; returns nullptr with `why` set on failure.
  static std::unique_ptr<OpenNiSource> open(const std::string& uri, bool file,
                                            const std::optional<io::Intrinsics>& k,
                                            std::string& why) {
    auto s = std::unique_ptr<OpenNiSource>(new OpenNiSource());
    s->file_ = file;
    if (file) {
      try {
        s->contents_ = io::scan_oni(uri);
        s->truths_ = read_truths(oni_truth_path(uri));
      } catch (const std::exception& e) {
        why = e.what();
        return nullptr;
      }
      if (s->contents_.playable == 0 && !s->contents_.problem.empty()) {
        why = uri + ": " + s->contents_.problem;
        return nullptr;
      }
    }
    if (openni::OpenNI::initialize() != openni::STATUS_OK) {
      why = std::string("OpenNI2 did not start: ") + oni_error();
      return nullptr;
    }
    if (!file) {
      openni::Array<openni::DeviceInfo> devices;
      openni::OpenNI::enumerateDevices(&devices);
      if (devices.getSize() == 0 && uri.empty()) {
        why =
            "no depth sensor found. Plug in an Asus Xtion / PrimeSense (works with Debian's "
            "libopenni2-0), or a Kinect v1 and use --freenect; or use --oni, --ply, --pcd, "
            "--depth-png or --synthetic";
        return nullptr;
      }
    }
    const char* target = uri.empty() ? openni::ANY_DEVICE : uri.c_str();
    if (s->device_.open(target) != openni::STATUS_OK) {
      why = (file ? uri + ": cannot play this recording (" : "cannot open the depth sensor (") +
            oni_error() + ")";
      return nullptr;
    }
    if (s->depth_.create(s->device_, openni::SENSOR_DEPTH) != openni::STATUS_OK ||
        s->depth_.start() != openni::STATUS_OK) {
      why = std::string("no depth stream: ") + oni_error();
      return nullptr;
    }
    if (file) {
      openni::PlaybackControl* pc = s->device_.getPlaybackControl();
      pc->setSpeed(-1.0f);  // manual: a frame each time we read one (reproducible)
      pc->setRepeatEnabled(false);
      s->frames_ = std::min<long>(pc->getNumberOfFrames(s->depth_), s->contents_.playable);
    }
    const openni::VideoMode mode = s->depth_.getVideoMode();
    const double w = mode.getResolutionX(), h = mode.getResolutionY();
    const double hfov = s->depth_.getHorizontalFieldOfView(),
                 vfov = s->depth_.getVerticalFieldOfView();
    if (k) {
      s->k_ = *k;
    } else if (hfov > 0.0 && hfov < 3.0 && vfov > 0.0 && vfov < 3.0) {
      s->k_ = {0.5 * w / std::tan(0.5 * hfov), 0.5 * h / std::tan(0.5 * vfov), 0.5 * w, 0.5 * h};
    } else {  // a stream without its field of view (OpenNI2's DummyDevice): a Kinect v1's
      const hs::DepthCamera kinect;
      const double zoom = w / kinect.width;
      s->k_ = {kinect.fx * zoom, kinect.fy * zoom, 0.5 * w - 0.5, 0.5 * h - 0.5};
      std::fprintf(stderr,
                   "track_kinect: %s reports no field of view; taking a Kinect v1's (fx %.1f "
                   "px at %d x %d)\n",
                   uri.empty() ? "the sensor" : uri.c_str(), s->k_.fx, static_cast<int>(w),
                   static_cast<int>(h));
    }
    s->scale_ = mode.getPixelFormat() == openni::PIXEL_FORMAT_DEPTH_100_UM ? 1e-4 : 1e-3;
    s->name_ = file ? uri : (uri.empty() ? "OpenNI2 device" : uri);
    return s;
  }
  ~OpenNiSource() override {
    depth_.stop();
    depth_.destroy();
    device_.close();
    // No OpenNI::shutdown(): it unloads the drivers, and Debian's DummyDevice crashes when
    // unloaded with its frame thread still running. The run ends with its source.
  }
  bool next(Input& in) override {
    if (file_ && read_ >= frames_) {
      if (!contents_.problem.empty())
        die(name_ + ": " + contents_.problem, exit_io);
      return false;
    }
    // readFrame blocks until a frame comes: a sensor pulled out, or a recording the player
    // stops delivering, would hang the run.
    openni::VideoStream* streams[] = {&depth_};
    int ready = -1;
    if (openni::OpenNI::waitForAnyStream(streams, 1, &ready, wait_ms) != openni::STATUS_OK)
      die(name_ + ": no depth frame within " + std::to_string(wait_ms / 1000) + " s after " +
              std::to_string(read_) + " frame(s)" + (file_ ? "" : " (unplugged?)"),
          exit_io);
    openni::VideoFrameRef f;
    if (depth_.readFrame(&f) != openni::STATUS_OK || !f.isValid())
      die(name_ + ": cannot read depth frame " + std::to_string(read_) + " (" + oni_error() + ")",
          exit_io);
    ++read_;
    const int w = f.getWidth(), h = f.getHeight();
    const auto* d = static_cast<const openni::DepthPixel*>(f.getData());
    const int stride = f.getStrideInBytes() / static_cast<int>(sizeof(openni::DepthPixel));
    in.points.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h),
                     Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; ++u) {
        const openni::DepthPixel raw = d[v * stride + u];
        if (raw == 0)
          continue;
        const double z = raw * scale_;
        in.points[static_cast<std::size_t>(v * w + u)] =
            Eigen::Vector3f(static_cast<float>((u - k_.cx) * z / k_.fx),
                            static_cast<float>((v - k_.cy) * z / k_.fy), static_cast<float>(z));
      }
    }
    in.truth.reset();
    if (static_cast<std::size_t>(read_ - 1) < truths_.size())
      in.truth = truths_[static_cast<std::size_t>(read_ - 1)];
    in.label.clear();
    in.width = w;
    in.height = h;
    in.stamp_s = static_cast<double>(f.getTimestamp()) * 1e-6;  // OpenNI2: microseconds
    return true;
  }
  [[nodiscard]] std::string describe() const override { return name_; }
  [[nodiscard]] io::Intrinsics intrinsics() const override { return k_; }
  [[nodiscard]] long size() const override { return file_ ? frames_ : -1; }

 private:
  OpenNiSource() = default;
  static constexpr int wait_ms = 5000;
  openni::Device device_;
  openni::VideoStream depth_;
  bool file_ = false;
  io::OniContents contents_;
  std::vector<hs::FrameTruth> truths_;
  long frames_ = 0, read_ = 0;
  io::Intrinsics k_{};
  double scale_ = 1e-3;
  std::string name_;
};
#endif

}  // namespace track_kinect
