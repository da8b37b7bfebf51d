// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// track_kinect's command line: the usage text, the options and their parser.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <handpose/synth.hpp>

#include "io/depth.hpp"

namespace track_kinect {

namespace hs = handpose::synth;
namespace io = handpose::io;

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

[[noreturn]] inline void die(const std::string& msg, int code = 2) {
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

inline std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, sep);)
    out.push_back(item);
  return out;
}

inline double number(const std::string& flag, const std::string& v) {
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

inline Options parse(int argc, char** argv) {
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

}  // namespace track_kinect
