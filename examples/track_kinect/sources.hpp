// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// track_kinect's depth sources: the synthetic sequences, files (PLY, PCD, depth PNG) and
// OpenNI2 (a device or a .oni recording).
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

#if HANDPOSE_HAVE_OPENNI2
#include <OpenNI.h>
#endif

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

// OpenNI2: a live device or a .oni file, depth in millimetres, 0 = no depth.
class OpenNiSource : public Source {
 public:
  // Opens the device (uri empty = any) or file; returns nullptr with `why` set on failure.
  static std::unique_ptr<OpenNiSource> open(const std::string& uri, bool file,
                                            const std::string& record, std::string& why) {
    if (openni::OpenNI::initialize() != openni::STATUS_OK) {
      why = std::string("OpenNI2 did not start: ") + oni_error();
      return nullptr;
    }
    auto s = std::unique_ptr<OpenNiSource>(new OpenNiSource());
    s->file_ = file;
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
      s->frames_ = pc->getNumberOfFrames(s->depth_);
    }
    const openni::VideoMode mode = s->depth_.getVideoMode();
    const double w = mode.getResolutionX(), h = mode.getResolutionY();
    const double hfov = s->depth_.getHorizontalFieldOfView(),
                 vfov = s->depth_.getVerticalFieldOfView();
    if (hfov > 0.0 && hfov < 3.0 && vfov > 0.0 && vfov < 3.0) {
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
    if (!record.empty()) {
      if (s->recorder_.create(record.c_str()) != openni::STATUS_OK ||
          s->recorder_.attach(s->depth_) != openni::STATUS_OK ||
          s->recorder_.start() != openni::STATUS_OK) {
        why = record + ": cannot record (" + oni_error() + ")";
        return nullptr;
      }
    }
    return s;
  }
  ~OpenNiSource() override {
    if (recorder_.isValid()) {
      recorder_.stop();
      recorder_.destroy();
    }
    depth_.stop();
    depth_.destroy();
    device_.close();
    // No OpenNI::shutdown(): it unloads the drivers, and Debian's DummyDevice crashes when
    // unloaded with its frame thread still running. The run ends with its source.
  }
  bool next(Input& in) override {
    if (file_ && read_ >= frames_)
      return false;
    // readFrame blocks until a frame comes: a sensor pulled out would hang the run. (A
    // recording plays a frame per readFrame, at speed -1, with nothing to wait for.)
    openni::VideoStream* streams[] = {&depth_};
    int ready = -1;
    if (!file_ &&
        openni::OpenNI::waitForAnyStream(streams, 1, &ready, wait_ms) != openni::STATUS_OK)
      die(name_ + ": no depth frame within " + std::to_string(wait_ms / 1000) + " s after " +
              std::to_string(read_) + " frame(s) (unplugged?)",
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
  openni::Recorder recorder_;
  bool file_ = false;
  long frames_ = 0, read_ = 0;
  io::Intrinsics k_{};
  double scale_ = 1e-3;
  std::string name_;
};
#endif

}  // namespace track_kinect
