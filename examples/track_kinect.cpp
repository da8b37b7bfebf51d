// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
//
// track_kinect: hand (and grasped object) pose from a depth camera, frame by frame, with a live
// view like the paper's interface (Fig. 5), JSON lines, a picture report and a summary.
//
// With no arguments it uses a connected OpenNI2 sensor if there is one, else it plays the
// built-in synthetic `ball` scene. Run `track_kinect --help` for the sources and outputs.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <handpose/matching.hpp>
#include <handpose/synth.hpp>

#include "common/report.hpp"
#include "common/synthetic.hpp"
#include "io/depth.hpp"
#include "io/pcd.hpp"
#include "io/ply.hpp"
#include "io/snapshot.hpp"

#if HANDPOSE_HAVE_OPENNI2
#include <OpenNI.h>
#endif

namespace {

namespace fs = std::filesystem;
namespace hs = handpose::synth;
namespace io = handpose::io;
namespace ex = handpose::examples;

constexpr const char* usage_text = R"(usage: track_kinect [SOURCE] [OPTIONS]

Sources (one; default: a connected OpenNI2 sensor, else --synthetic ball):
  --synthetic NAME      a synthetic sequence with ground truth: static, rotate, ball, bottle,
                        gestures; with --seed N, --hand-distance M, --noise-scale S, --frames N
  --device [URI]        a live OpenNI2 depth stream (the first device, or URI)
  --oni FILE            an OpenNI2 recording, frame by frame
  --record FILE         with --device: also record the stream to FILE (.oni)
  --ply PATH...         PLY clouds, or folders of them (in name order)
  --pcd PATH...         PCD clouds, or folders of them
  --depth-png PATH...   depth images, or folders of them, with
                        --intrinsics fx,fy,cx,cy (default 525,525,319.5,239.5),
                        --depth-scale S (metres per unit, default 0.001),
                        --depth-encoding u16|nyu (nyu: 8-bit RGB, mm = G * 256 + B),
                        --max-depth M (values at or beyond M metres are no depth)
Matching:
  --mode gestures|grasping|auto   (default: from the synthetic sequence; gestures otherwise)
  --gestures a,b,...    the gesture templates to match (default: palm,gun,fist for sensors)
  --threads N           threads for the stochastic searches (default 2)
  --no-planes           no background plane removal (nothing planar behind the hand, as in
                        the NYU frames, whose background is clipped at 2 m)
Output:
  --json FILE           one JSON object per frame and line
  --report DIR          plots of RMSE and probabilities over time, snapshots, index.html
  --quiet               only the summary
  --max-frames N        stop after N frames
)";

[[noreturn]] void die(const std::string& msg, int code = 2) {
  std::fprintf(stderr, "track_kinect: %s\n", msg.c_str());
  std::exit(code);
}

struct Options {
  std::string source;  // synthetic, device, oni, ply, pcd, depth-png
  std::string sequence = "ball";
  std::uint64_t seed = 1;
  double hand_distance = 1.8, noise_scale = 1.0;
  int frames = 0;
  std::vector<std::string> paths;
  std::string uri, record;
  io::DepthParams depth;
  std::string mode;
  std::vector<std::string> gestures;
  int threads = 2;
  std::string json, report;
  bool quiet = false;
  bool no_planes = false;
  long max_frames = -1;
};

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, sep);)
    out.push_back(item);
  return out;
}

double number(const std::string& flag, const std::string& v) {
  try {
    std::size_t used = 0;
    const double d = std::stod(v, &used);
    if (used != v.size())
      throw std::invalid_argument(v);
    return d;
  } catch (const std::exception&) {
    die(flag + " needs a number, not '" + v + "'");
  }
}

Options parse(int argc, char** argv) {
  Options o;
  const auto set_source = [&](const std::string& s) {
    if (!o.source.empty() && o.source != s)
      die("one source at a time (got --" + o.source + " and --" + s + ")");
    o.source = s;
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc || std::string(argv[i + 1]).rfind("--", 0) == 0)
        die("missing value after " + a);
      return argv[++i];
    };
    const auto values = [&]() {
      while (i + 1 < argc && std::string(argv[i + 1]).rfind("--", 0) != 0)
        o.paths.push_back(argv[++i]);
      if (o.paths.empty())
        die(a + " needs at least one file or folder");
    };
    if (a == "--help" || a == "-h") {
      std::fputs(usage_text, stdout);
      std::exit(0);
    } else if (a == "--synthetic") {
      set_source("synthetic");
      o.sequence = value();
      const auto names = hs::sequence_names();
      if (std::find(names.begin(), names.end(), o.sequence) == names.end())
        die("unknown synthetic sequence '" + o.sequence +
            "' (static, rotate, ball, bottle, gestures)");
    } else if (a == "--device") {
      set_source("device");
      if (i + 1 < argc && std::string(argv[i + 1]).rfind("--", 0) != 0)
        o.uri = argv[++i];
    } else if (a == "--oni") {
      set_source("oni");
      o.uri = value();
    } else if (a == "--record") {
      o.record = value();
    } else if (a == "--ply" || a == "--pcd" || a == "--depth-png") {
      set_source(a.substr(2));
      values();
    } else if (a == "--intrinsics") {
      const auto v = split(value(), ',');
      if (v.size() != 4)
        die("--intrinsics needs fx,fy,cx,cy");
      o.depth.intrinsics = {number(a, v[0]), number(a, v[1]), number(a, v[2]), number(a, v[3])};
    } else if (a == "--depth-scale") {
      o.depth.scale = number(a, value());
    } else if (a == "--depth-encoding") {
      const std::string e = value();
      if (e == "u16")
        o.depth.encoding = io::DepthEncoding::u16;
      else if (e == "nyu")
        o.depth.encoding = io::DepthEncoding::nyu;
      else
        die("--depth-encoding is u16 or nyu, not '" + e + "'");
    } else if (a == "--max-depth") {
      o.depth.max_depth = number(a, value());
    } else if (a == "--seed") {
      o.seed = static_cast<std::uint64_t>(number(a, value()));
    } else if (a == "--hand-distance") {
      o.hand_distance = number(a, value());
    } else if (a == "--noise-scale") {
      o.noise_scale = number(a, value());
    } else if (a == "--frames") {
      o.frames = static_cast<int>(number(a, value()));
    } else if (a == "--mode") {
      o.mode = value();
      if (o.mode != "gestures" && o.mode != "grasping" && o.mode != "auto")
        die("--mode is gestures, grasping or auto");
    } else if (a == "--gestures") {
      o.gestures = split(value(), ',');
    } else if (a == "--threads") {
      o.threads = static_cast<int>(number(a, value()));
    } else if (a == "--json") {
      o.json = value();
    } else if (a == "--report") {
      o.report = value();
    } else if (a == "--no-planes") {
      o.no_planes = true;
    } else if (a == "--quiet") {
      o.quiet = true;
    } else if (a == "--max-frames") {
      o.max_frames = static_cast<long>(number(a, value()));
    } else {
      die("unknown option '" + a + "' (see --help)");
    }
  }
  if (!o.record.empty() && o.source != "device")
    die("--record needs --device");
  if (o.threads < 0 || o.frames < 0)
    die("--threads and --frames must be >= 0");
  return o;
}

// --- Sources -------------------------------------------------------------------------------

struct Input {
  std::vector<Eigen::Vector3f> points;  // [m] camera frame, NaN where no depth
  std::optional<hs::FrameTruth> truth;
  std::string label;  // file name, or empty
  std::optional<double> stamp_s;  // [s] the sensor's time stamp, where the source has one
};

class Source {
 public:
  virtual ~Source() = default;
  virtual bool next(Input& in) = 0;  // false at the end
  [[nodiscard]] virtual std::string describe() const = 0;
  [[nodiscard]] virtual io::Intrinsics intrinsics() const = 0;
  [[nodiscard]] virtual long size() const { return -1; }  // frames, -1 = unknown (live)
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
  explicit FileSource(const Options& o) : kind_(o.source), depth_(o.depth) {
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
          die(p + ": no " + ext + " files in this folder");
        files_.insert(files_.end(), in_dir.begin(), in_dir.end());
      } else if (fs::exists(p)) {
        files_.push_back(p);
      } else {
        die(p + ": no such file or folder");
      }
    }
  }
  bool next(Input& in) override {
    if (i_ >= files_.size())
      return false;
    const std::string& f = files_[i_++];
    in.truth.reset();
    in.stamp_s.reset();  // files carry no clock
    in.label = fs::path(f).filename().string();
    try {
      if (kind_ == "ply") {
        in.points = io::read_ply(f);
      } else if (kind_ == "pcd") {
        in.points = io::read_pcd(f).points;
      } else {
        in.points = io::depth_to_cloud(io::read_png(f), depth_, f).points;
      }
    } catch (const std::exception& e) {
      die(e.what(), 1);
    }
    return true;
  }
  [[nodiscard]] std::string describe() const override {
    return std::to_string(files_.size()) + " " + kind_ + " file(s)";
  }
  [[nodiscard]] io::Intrinsics intrinsics() const override { return depth_.intrinsics; }
  [[nodiscard]] long size() const override { return static_cast<long>(files_.size()); }

 private:
  std::string kind_;
  io::DepthParams depth_;
  std::vector<std::string> files_;
  std::size_t i_ = 0;
};

#if HANDPOSE_HAVE_OPENNI2
// OpenNI2's last error on one line (it comes with tabs and newlines).
std::string oni_error() {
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
            "libopenni2-0), or a Kinect v1 with libfreenect's OpenNI2 driver installed; or "
            "use --oni, --ply, --pcd, --depth-png or --synthetic";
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
    s->k_ = {0.5 * w / std::tan(0.5 * s->depth_.getHorizontalFieldOfView()),
             0.5 * h / std::tan(0.5 * s->depth_.getVerticalFieldOfView()), 0.5 * w, 0.5 * h};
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
    openni::OpenNI::shutdown();
  }
  bool next(Input& in) override {
    if (file_ && read_ >= frames_)
      return false;
    openni::VideoFrameRef f;
    if (depth_.readFrame(&f) != openni::STATUS_OK || !f.isValid())
      return false;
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
    in.stamp_s = static_cast<double>(f.getTimestamp()) * 1e-6;  // OpenNI2: microseconds
    return true;
  }
  [[nodiscard]] std::string describe() const override { return name_; }
  [[nodiscard]] io::Intrinsics intrinsics() const override { return k_; }
  [[nodiscard]] long size() const override { return file_ ? frames_ : -1; }

 private:
  OpenNiSource() = default;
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

std::unique_ptr<Source> make_source(Options& o) {
  if (o.source == "synthetic")
    return std::make_unique<SyntheticSource>(o);
  if (o.source == "ply" || o.source == "pcd" || o.source == "depth-png")
    return std::make_unique<FileSource>(o);
#if HANDPOSE_HAVE_OPENNI2
  std::string why;
  if (o.source == "device" || o.source == "oni") {
    auto s = OpenNiSource::open(o.uri, o.source == "oni", o.record, why);
    if (!s)
      die(why, 1);
    return s;
  }
  // No source named: a sensor if one is connected, else the synthetic scene.
  if (auto s = OpenNiSource::open("", false, "", why)) {
    o.source = "device";
    return s;
  }
  std::fprintf(stderr,
               "track_kinect: %s.\ntrack_kinect: playing the built-in synthetic '%s' scene.\n",
               why.c_str(), o.sequence.c_str());
#else
  if (o.source == "device" || o.source == "oni")
    die("built without OpenNI2: install libopenni2-dev (Debian) and rebuild", 1);
  std::fprintf(stderr,
               "track_kinect: built without OpenNI2, no sensor; playing the built-in synthetic "
               "'%s' scene.\n",
               o.sequence.c_str());
#endif
  o.source = "synthetic";
  return std::make_unique<SyntheticSource>(o);
}

// --- Output --------------------------------------------------------------------------------

using handpose::state_name;

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string json_number(double v) {
  if (!std::isfinite(v))
    return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

std::string json_matrix(const Eigen::Isometry3d& T) {
  std::string out = "[";
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c)
      out += (r || c ? ", " : "") + json_number(T.matrix()(r, c));
  }
  return out + "]";
}

std::string json_frame(long frame, const handpose::FrameResult& r, const Input& in) {
  std::string s =
      "{\"frame\": " + std::to_string(frame) + ", \"state\": " + json_string(state_name(r.state));
  if (!in.label.empty())
    s += ", \"source\": " + json_string(in.label);
  if (in.stamp_s)
    s += ", \"stamp_s\": " + json_number(*in.stamp_s);
  s += ", \"clusters\": " + std::to_string(r.cluster_count) + ", \"tracks\": [";
  for (std::size_t k = 0; k < r.tracks.size(); ++k) {
    const auto& t = r.tracks[k];
    s += (k ? ", " : "") + std::string("{\"role\": ") + json_string(t.role) +
         ", \"template\": " + json_string(t.template_name) +
         ", \"T_camera_model\": " + json_matrix(t.T_camera_model) +
         ", \"rmse\": " + json_number(t.rmse) + ", \"score\": " + json_number(t.score) +
         ", \"fitness\": " + json_number(t.fitness) +
         ", \"cluster\": " + std::to_string(t.cluster) + ", \"candidates\": [";
    for (std::size_t c = 0; c < t.candidates.size(); ++c) {
      const auto& cd = t.candidates[c];
      s += (c ? ", " : "") + std::string("{\"template\": ") + json_string(cd.template_name) +
           ", \"rmse\": " + json_number(cd.rmse) + ", \"score\": " + json_number(cd.score) +
           ", \"probability\": " + json_number(cd.probability) + "}";
    }
    s += "]}";
  }
  const auto& tm = r.timings_ms;
  s += "], \"timings_ms\": {\"planes\": " + json_number(tm.planes) +
       ", \"clusters\": " + json_number(tm.clusters) +
       ", \"matching\": " + json_number(tm.matching) + ", \"total\": " + json_number(tm.total) +
       "}";
  if (in.truth) {
    const auto& t = *in.truth;
    s += ", \"truth\": {\"gesture\": " + json_string(t.gesture) +
         ", \"T_camera_hand\": " + json_matrix(t.T_camera_hand);
    if (!t.object.empty()) {
      s += ", \"object\": " + json_string(t.object) +
           ", \"T_camera_object\": " + json_matrix(t.T_camera_object);
    }
    s += std::string(", \"touching\": ") + (t.touching ? "true" : "false") + "}";
  }
  return s + "}";
}

// The live view: the state, the best template per tracked thing, a bar per candidate's
// probability, the RMSE and the frame rate.
std::string live_view(const std::string& what, long frame, long total, double fps,
                      const handpose::FrameResult& r, const Input& in) {
  std::string s;
  char buf[256];
  std::snprintf(buf, sizeof buf, "handpose track_kinect  %s  frame %ld%s  %.1f fps\n", what.c_str(),
                frame, total > 0 ? ("/" + std::to_string(total)).c_str() : "", fps);
  s += buf;
  std::snprintf(
      buf, sizeof buf,
      "state %-11s clusters %zu   planes %.1f  clusters %.1f  matching %.1f  total %.1f ms\n",
      state_name(r.state), r.cluster_count, r.timings_ms.planes, r.timings_ms.clusters,
      r.timings_ms.matching, r.timings_ms.total);
  s += buf;
  if (in.truth) {
    const auto& t = *in.truth;
    s += "truth " + (t.touching ? "hand_" + t.object : t.gesture) +
         (t.object.empty() || t.touching ? "" : " + " + t.object) + "\n";
  }
  if (r.tracks.empty())
    s += "\n  (nothing tracked)\n";
  for (const auto& t : r.tracks) {
    std::snprintf(buf, sizeof buf, "\n%-6s %-14s rmse %5.1f mm  fitness %.2f\n", t.role.c_str(),
                  t.template_name.c_str(), t.rmse * 1e3, t.fitness);
    s += buf;
    double top = 0.0;
    for (const auto& c : t.candidates)
      top = std::max(top, c.probability);
    for (const auto& c : t.candidates) {
      const int full = 30;
      const int n = top > 0.0 ? static_cast<int>(std::lround(full * c.probability / top)) : 0;
      std::string bar;
      for (int k = 0; k < full; ++k)
        bar += k < n ? "\u2588" : "\u00b7";
      std::snprintf(buf, sizeof buf, "  %-14s %s %5.3f  %5.1f mm%s\n", c.template_name.c_str(),
                    bar.c_str(), c.probability, c.rmse * 1e3,
                    c.template_name == t.template_name ? "  <" : "");
      s += buf;
    }
  }
  return s;
}

std::atomic<bool> g_stop{false};

}  // namespace

int main(int argc, char** argv) {
  Options o = parse(argc, argv);
  std::unique_ptr<Source> src = make_source(o);
  const bool synthetic = o.source == "synthetic";

  // Templates and matching settings.
  hs::TemplateParams tp;
  if (synthetic)
    tp.distance = o.hand_distance;
  const handpose::TemplateSet all = hs::make_templates(tp);
  const std::string seq = synthetic ? o.sequence : "";
  handpose::EstimatorParams ep = ex::estimator_params_for(seq, o.seed, o.threads);
  handpose::TemplateSet set = ex::template_set_for(seq, all);
  if (!synthetic)
    ep.matcher.gestures = {"palm", "gun", "fist"};
  if (o.mode == "grasping" || o.mode == "auto") {
    set = ex::template_set_for("ball", all);  // every template
    ep.matcher.mode =
        o.mode == "grasping" ? handpose::MatchMode::grasping : handpose::MatchMode::automatic;
  } else if (o.mode == "gestures") {
    ep.matcher.mode = handpose::MatchMode::gestures;
  }
  if (!o.gestures.empty())
    ep.matcher.gestures = o.gestures;
  if (o.no_planes)
    ep.planes.max_planes = 0;
  std::optional<handpose::HandPoseEstimator> est;
  try {
    est.emplace(std::move(set), ep);
  } catch (const std::exception& e) {
    die(e.what());
  }

  std::ofstream json;
  if (!o.json.empty()) {
    json.open(o.json);
    if (!json)
      die(o.json + ": cannot write", 1);
  }
  if (!o.report.empty()) {
    std::error_code ec;
    fs::create_directories(o.report, ec);
    if (ec)
      die(o.report + ": cannot create (" + ec.message() + ")", 1);
  }
  const bool tty = isatty(STDOUT_FILENO) != 0;
  std::signal(SIGINT, [](int) { g_stop = true; });

  // Snapshot frames for the report: five spread over a known length, else every 30th.
  const long total = o.max_frames >= 0 && (src->size() < 0 || o.max_frames < src->size())
                         ? o.max_frames
                         : src->size();
  std::vector<long> snapshot_at;
  if (total > 0) {
    for (int k = 0; k < 5; ++k)
      snapshot_at.push_back((total - 1) * k / 4);
  }
  const auto want_snapshot = [&](long f) {
    if (total > 0)
      return std::find(snapshot_at.begin(), snapshot_at.end(), f) != snapshot_at.end();
    return f % 30 == 0 && f <= 30 * 11;
  };

  ex::Accuracy accuracy;
  std::vector<double> hand_rmse, object_rmse;
  std::map<std::string, std::vector<double>> probabilities;  // hand candidates over time
  std::vector<std::string> snapshots;
  double sum_planes = 0, sum_clusters = 0, sum_matching = 0, sum_total = 0, first_ms = 0;
  std::map<std::string, int> chosen;  // frames per chosen hand template
  long frame = 0;
  Input in;
  const auto start = std::chrono::steady_clock::now();
  while (!g_stop && (o.max_frames < 0 || frame < o.max_frames) && src->next(in)) {
    // A source without time stamps (files) is taken as frames 1/30 s apart.
    const handpose::FrameResult& r =
        in.stamp_s ? est->process(in.points, *in.stamp_s) : est->process(in.points);
    const auto& tm = r.timings_ms;
    if (frame == 0)
      first_ms = tm.total;
    sum_planes += tm.planes;
    sum_clusters += tm.clusters;
    sum_matching += tm.matching;
    sum_total += tm.total;
    if (in.truth)
      accuracy.add(r, *in.truth);
    const handpose::Track* hand = r.track("hand");
    const handpose::Track* object = r.track("object");
    if (hand != nullptr)
      ++chosen[hand->template_name];
    if (json)
      json << json_frame(frame, r, in) << '\n';
    if (!o.report.empty()) {
      const double nan = std::numeric_limits<double>::quiet_NaN();
      hand_rmse.push_back(hand != nullptr ? hand->rmse * 1e3 : nan);
      object_rmse.push_back(object != nullptr ? object->rmse * 1e3 : nan);
      for (auto& [name, v] : probabilities)
        v.resize(static_cast<std::size_t>(frame), nan);
      if (hand != nullptr) {
        for (const auto& c : hand->candidates) {
          auto& v = probabilities[c.template_name];
          v.resize(static_cast<std::size_t>(frame), nan);
          v.push_back(c.probability);
        }
      }
      if (want_snapshot(frame)) {
        const io::Intrinsics k = src->intrinsics();
        io::Canvas canvas(640, 480);
        io::draw_cloud(canvas, in.points, k, est->background().remaining, est->clusters().labels,
                       0.4, 3.0);
        for (const auto& t : r.tracks) {
          if (const handpose::Template* tpl = est->matcher().templates().find(t.template_name))
            io::draw_template(canvas, tpl->cloud, t.T_camera_model, k);
        }
        char name[64];
        std::snprintf(name, sizeof name, "frame_%05ld.png", frame);
        io::write_png((fs::path(o.report) / name).string(), canvas.width, canvas.height, 3,
                      canvas.rgb);
        snapshots.push_back(name);
      }
    }
    ++frame;
    if (!o.quiet) {
      const double fps = 1000.0 * static_cast<double>(frame) / std::max(sum_total, 1e-9);
      if (tty) {
        std::printf("\x1b[H\x1b[2J%s",
                    live_view(src->describe(), frame - 1, total, fps, r, in).c_str());
      } else {
        std::printf("frame %ld %s", frame - 1, state_name(r.state));
        for (const auto& t : r.tracks)
          std::printf("  %s %s rmse %.1f mm", t.role.c_str(), t.template_name.c_str(),
                      t.rmse * 1e3);
        std::printf("  %.1f ms\n", tm.total);
      }
      std::fflush(stdout);
    }
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  // Summary.
  const double n = std::max<long>(frame, 1);
  std::printf("\nsummary: %s, %ld frames, %.1f fps (processing), %.1f s in all\n",
              src->describe().c_str(), frame, 1000.0 * n / std::max(sum_total, 1e-9), wall);
  std::printf(
      "  time per frame: planes %.2f ms, clusters %.2f ms, matching %.2f ms, total %.2f ms"
      " (first frame %.1f ms)\n",
      sum_planes / n, sum_clusters / n, sum_matching / n, sum_total / n, first_ms);
  if (!chosen.empty()) {
    std::printf("  hand templates chosen:");
    for (const auto& [name, count] : chosen)
      std::printf(" %s %d", name.c_str(), count);
    std::printf("\n");
  }
  if (accuracy.frames > 0) {
    std::printf(
        "  accuracy: best template right in %.1f%% of frames; hand error median %.2f deg"
        " / %.2f mm (95%%: %.2f deg / %.2f mm)\n",
        100.0 * accuracy.gesture_accuracy(), ex::percentile(accuracy.rot_deg, 0.5),
        ex::percentile(accuracy.trans_mm, 0.5), ex::percentile(accuracy.rot_deg, 0.95),
        ex::percentile(accuracy.trans_mm, 0.95));
    if (!accuracy.object_mm.empty()) {
      std::printf(
          "  object %s on the first frame; translation error median %.2f mm; "
          "interaction chosen in %d of %d touching frames\n",
          accuracy.object_identified ? "identified" : "NOT identified",
          ex::percentile(accuracy.object_mm, 0.5), accuracy.interaction_chosen, accuracy.touching);
    }
  }
  if (!o.report.empty()) {
    const fs::path dir(o.report);
    ex::write_svg_plot((dir / "rmse.svg").string(), "RMSE of the chosen template", "RMSE [mm]",
                       {{"hand", hand_rmse}, {"object", object_rmse}});
    std::vector<ex::Series> ps;
    for (auto& [name, v] : probabilities) {
      v.resize(static_cast<std::size_t>(frame), std::numeric_limits<double>::quiet_NaN());
      ps.push_back({name, v});
    }
    ex::write_svg_plot((dir / "probabilities.svg").string(), "Probability of each hand template",
                       "p", ps);
    std::ofstream html(dir / "index.html");
    html << "<!doctype html><meta charset=\"utf-8\"><title>handpose report</title>\n"
         << "<style>body{font-family:sans-serif;max-width:1400px;margin:2em auto}"
            "img{margin:4px;border:1px solid #ccc}</style>\n"
         << "<h1>handpose track_kinect</h1><p>" << ex::svg_escape(src->describe()) << ": " << frame
         << " frames, " << 1000.0 * n / std::max(sum_total, 1e-9) << " fps; per frame planes "
         << sum_planes / n << " ms, clusters " << sum_clusters / n << " ms, matching "
         << sum_matching / n << " ms.</p>\n";
    if (accuracy.frames > 0) {
      html << "<p>Best template right in " << 100.0 * accuracy.gesture_accuracy()
           << "% of frames; hand error median " << ex::percentile(accuracy.rot_deg, 0.5)
           << " deg / " << ex::percentile(accuracy.trans_mm, 0.5) << " mm.</p>\n";
    }
    html << "<img src=\"rmse.svg\"><img src=\"probabilities.svg\">\n<h2>Snapshots</h2>"
            "<p>The clustered cloud (clusters tinted, background grey) with the matched "
            "templates in green.</p>\n";
    for (const auto& s : snapshots)
      html << "<figure style=\"display:inline-block\"><img src=\"" << s << "\" width=\"480\">"
           << "<figcaption>" << s << "</figcaption></figure>\n";
    if (!html)
      die((dir / "index.html").string() + ": cannot write", 1);
    std::printf("  report: %s\n", (dir / "index.html").string().c_str());
  }
  return 0;
}
