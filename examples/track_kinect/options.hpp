// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// track_kinect's command line: the usage text, the options and their parser.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <handpose/synth.hpp>

#include "common/args.hpp"
#include "io/depth.hpp"
#include "track_kinect/failure.hpp"

namespace track_kinect {

namespace hs = handpose::synth;
namespace io = handpose::io;

constexpr const char* usage_text = R"(usage: track_kinect [SOURCE] [OPTIONS]

Sources (one; default: a Kinect v1 through libfreenect, else an OpenNI2 sensor, else
--synthetic ball):
  --synthetic NAME      a synthetic sequence with ground truth: static, rotate, ball, bottle,
                        gestures; with
                        --hand-distance M (metres, 0.6-3.7, default 1.8),
                        --noise-scale S (0-10, default 1; 0: noise-free),
                        --frames N (0-1000000; default 0: the sequence's own length)
                        (also allowed with no source named: they apply when the synthetic
                        scene plays)
  --freenect [INDEX]    a Kinect v1 through libfreenect (device INDEX, 0-63, default 0): raw
                        11-bit depth, 1/z = -0.0030711016 raw + 3.3309495161 (Burrus), the
                        Kinect v1's intrinsics 575.8,575.8,319.5,239.5 unless --intrinsics;
                        a fakenect dump with `fakenect DUMP track_kinect --freenect`
  --device [URI]        a live OpenNI2 depth stream (the first device, or URI), with the
                        intrinsics of its field of view unless --intrinsics
  --oni FILE            an OpenNI2 recording, frame by frame (a recording without a principal
                        point: the image's centre unless --intrinsics)
  --record FILE         any image source saved as an OpenNI2 recording (.oni; depth in mm,
                        the focal lengths as its field of view; a synthetic scene's truth
                        beside it in FILE.truth.tsv)
  --record-fakenect DIR any 640 x 480 source saved as a fakenect dump in DIR (raw readings
                        as --freenect reads them; a synthetic scene's truth beside them)
  --ply PATH...         PLY clouds, or folders of them (in name order)
  --pcd PATH...         PCD clouds, or folders of them
  --depth-png PATH...   depth images, or folders of them, with
                        --intrinsics fx,fy,cx,cy (pixels; fx, fy 1-100000, cx, cy within
                        +-100000; default 525,525,319.5,239.5),
                        --depth-scale S (metres per unit, 1e-6-1, default 0.001),
                        --depth-encoding u16|nyu (u16: 16-bit grey; nyu: 8-bit RGB,
                        mm = G * 256 + B),
                        --max-depth M (metres, 0.01-100: values at or beyond are no depth),
                        --max-pixels N (images up to N pixels, 1-1073741824, default 16777216:
                        4096 x 4096; more than any depth sensor gives)
  --skip-bad-files      with --ply, --pcd, --depth-png: a file that cannot be read is named,
                        counted in the summary and skipped (default: it ends the run)
Matching:
  --mode gestures|grasping|auto   (default: from the synthetic sequence; gestures otherwise)
  --gestures a,b,...    the gesture templates to match (default: palm,gun,fist for sensors)
  --threads N           threads for the stochastic searches (0-256, default 2; 0: all cores)
  --seed N              the searches' seed, and the synthetic noise's (0-18446744073709551615,
                        default 1)
  --no-planes           no background plane removal (nothing planar behind the hand, as in
                        the NYU frames, whose background is clipped at 2 m)
Output:
  --json FILE           one JSON object per frame and line, each line written whole as its
                        frame ends
  --report DIR          plots of RMSE and probabilities over time, snapshots, index.html
  --quiet               only the summary
  --max-frames N        stop after N frames (0 or more; default: every frame)

SIGINT or SIGTERM stops after the frame in hand; the JSON and the report hold every frame
processed. Any failure ends with one line on stderr naming the input and the reason, after
the JSON and the report of the frames before it are written. Exit codes: 0 done (or stopped),
1 an input could not be read or an output written, 2 a wrong command line, 3 out of memory,
4 an unexpected error in the library (please report it).
)";

struct Options {
  std::string source;  // synthetic, device, oni, ply, pcd, depth-png
  std::string sequence = "ball";
  std::uint64_t seed = 1;
  double hand_distance = 1.8, noise_scale = 1.0;
  int frames = 0;
  std::vector<std::string> paths;
  std::string uri, record;
  int freenect_index = 0;
  std::string record_fakenect;
  bool intrinsics_given = false;
  io::DepthParams depth;
  io::PngLimits png;
  std::string mode;
  std::vector<std::string> gestures;
  int threads = 2;
  std::string json, report;
  bool quiet = false;
  bool no_planes = false;
  bool skip_bad_files = false;
  long max_frames = -1;  ///< -1: every frame
};

inline std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, sep);)
    out.push_back(item);
  return out;
}

/// `v` as a whole number in [lo, hi]; dies naming `flag` otherwise.
template <class Int>
Int integer(const std::string& flag, const std::string& v, Int lo, Int hi) {
  try {
    return handpose::examples::parse_integer(flag, v, lo, hi);
  } catch (const std::invalid_argument& e) {
    die(e.what());
  }
}

/// `v` as a finite number in [lo, hi]; dies naming `flag` otherwise.
inline double number(const std::string& flag, const std::string& v, double lo, double hi) {
  try {
    return handpose::examples::parse_number(flag, v, lo, hi);
  } catch (const std::invalid_argument& e) {
    die(e.what());
  }
}

inline Options parse(int argc, char** argv) {
  Options o;
  std::vector<std::string> synthetic_only, depth_only;  // the options given, to check they apply
  const auto set_source = [&](const std::string& s) {
    if (!o.source.empty() && o.source != s)
      die("one source at a time (got --" + o.source + " and --" + s + ")");
    o.source = s;
  };
  const hs::DepthCamera camera;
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
      std::exit(exit_ok);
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
    } else if (a == "--freenect") {
      set_source("freenect");
      if (i + 1 < argc && std::string(argv[i + 1]).rfind("--", 0) != 0)
        o.freenect_index = integer(a, argv[++i], 0, 63);
    } else if (a == "--record-fakenect") {
      o.record_fakenect = value();
    } else if (a == "--oni") {
      set_source("oni");
      o.uri = value();
    } else if (a == "--record") {
      o.record = value();
    } else if (a == "--ply" || a == "--pcd" || a == "--depth-png") {
      set_source(a.substr(2));
      values();
    } else if (a == "--skip-bad-files") {
      o.skip_bad_files = true;
    } else if (a == "--intrinsics") {
      o.intrinsics_given = true;
      const auto v = split(value(), ',');
      if (v.size() != 4)
        die("--intrinsics needs fx,fy,cx,cy");
      o.depth.intrinsics = {
          number("--intrinsics fx", v[0], 1.0, 1e5), number("--intrinsics fy", v[1], 1.0, 1e5),
          number("--intrinsics cx", v[2], -1e5, 1e5), number("--intrinsics cy", v[3], -1e5, 1e5)};
    } else if (a == "--depth-scale") {
      depth_only.push_back(a);
      o.depth.scale = number(a, value(), 1e-6, 1.0);
    } else if (a == "--depth-encoding") {
      depth_only.push_back(a);
      const std::string e = value();
      if (e == "u16")
        o.depth.encoding = io::DepthEncoding::u16;
      else if (e == "nyu")
        o.depth.encoding = io::DepthEncoding::nyu;
      else
        die("--depth-encoding is u16 or nyu, not '" + e + "'");
    } else if (a == "--max-depth") {
      depth_only.push_back(a);
      o.depth.max_depth = number(a, value(), 0.01, 100.0);
    } else if (a == "--max-pixels") {
      depth_only.push_back(a);
      o.png.max_pixels = integer<std::int64_t>(a, value(), 1, std::int64_t{1} << 30);
    } else if (a == "--seed") {
      o.seed = integer<std::uint64_t>(a, value(), 0, std::numeric_limits<std::uint64_t>::max());
    } else if (a == "--hand-distance") {
      synthetic_only.push_back(a);
      o.hand_distance =
          number(a, value(), camera.min_range + 0.1, camera.max_range - 0.3);  // as the sequences
    } else if (a == "--noise-scale") {
      synthetic_only.push_back(a);
      o.noise_scale = number(a, value(), 0.0, 10.0);
    } else if (a == "--frames") {
      synthetic_only.push_back(a);
      o.frames = integer(a, value(), 0, 1'000'000);
    } else if (a == "--mode") {
      o.mode = value();
      if (o.mode != "gestures" && o.mode != "grasping" && o.mode != "auto")
        die("--mode is gestures, grasping or auto");
    } else if (a == "--gestures") {
      o.gestures = split(value(), ',');
      if (o.gestures.empty())
        die("--gestures needs at least one name");
      const auto& known = hs::gesture_names();
      for (const auto& g : o.gestures) {
        if (std::find(known.begin(), known.end(), g) == known.end()) {
          std::string list;
          for (const auto& k : known)
            list += (list.empty() ? "" : ", ") + k;
          die("--gestures: '" + g + "' is not a gesture template (gestures: " + list + ")");
        }
      }
    } else if (a == "--threads") {
      o.threads = integer(a, value(), 0, 256);
    } else if (a == "--json") {
      o.json = value();
    } else if (a == "--report") {
      o.report = value();
    } else if (a == "--no-planes") {
      o.no_planes = true;
    } else if (a == "--quiet") {
      o.quiet = true;
    } else if (a == "--max-frames") {
      o.max_frames = integer(a, value(), 0L, std::numeric_limits<long>::max());
    } else {
      die("unknown option '" + a + "' (see --help)");
    }
  }
  // An option that the chosen source would ignore is an error: the user meant something else.
  if (!synthetic_only.empty() && !o.source.empty() && o.source != "synthetic")
    die(synthetic_only.front() + " applies to --synthetic only, not to --" + o.source);
  if (!depth_only.empty() && o.source != "depth-png")
    die(depth_only.front() + " applies to --depth-png only" +
        (o.source.empty() ? std::string() : ", not to --" + o.source));
  if (o.intrinsics_given && o.source != "depth-png" && o.source != "freenect" &&
      o.source != "oni" && o.source != "device")
    die("--intrinsics applies to --depth-png, --freenect, --oni and --device only" +
        (o.source.empty() ? std::string() : ", not to --" + o.source));
  if (o.skip_bad_files && o.source != "ply" && o.source != "pcd" && o.source != "depth-png")
    die("--skip-bad-files applies to --ply, --pcd and --depth-png only");
  return o;
}

}  // namespace track_kinect
