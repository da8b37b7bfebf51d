// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// A synthetic scene's truth kept beside a recording of it, so that a replay is scored.
#pragma once

#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include <handpose/synth.hpp>

#include "track_kinect/failure.hpp"

namespace track_kinect {

namespace fs = std::filesystem;
namespace hs = handpose::synth;

/// A synthetic frame's truth beside a recording, one line per depth frame, so that replaying
/// it scores the accuracy as the synthetic source does: handpose_truth.tsv in a fakenect dump,
/// FILE.truth.tsv beside FILE.oni.
inline constexpr const char* truth_file_name = "handpose_truth.tsv";
[[nodiscard]] inline fs::path oni_truth_path(const fs::path& oni) {
  return fs::path(oni.string() + ".truth.tsv");
}

inline std::string truth_line(const hs::FrameTruth& t) {
  std::ostringstream s;
  s.precision(17);
  const auto pose = [&](const Eigen::Isometry3d& T) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c)
        s << '\t' << T.matrix()(r, c);
  };
  s << t.gesture << '\t' << (t.object.empty() ? "-" : t.object) << '\t' << (t.touching ? 1 : 0)
    << '\t' << handpose::handedness_name(t.handedness);
  pose(t.T_camera_hand);
  pose(t.T_camera_object);
  return s.str();
}

/// The truths in `file`, one per depth frame; empty when there is no such file.
/// @throws std::runtime_error naming the file and line of a malformed line
inline std::vector<hs::FrameTruth> read_truths(const fs::path& file) {
  std::vector<hs::FrameTruth> out;
  std::ifstream in(file);
  std::string line;
  for (long n = 1; std::getline(in, line); ++n) {
    std::istringstream s(line);
    hs::FrameTruth t;
    std::string object, hand;
    int touching = 0;
    s >> t.gesture >> object >> touching >> hand;
    for (auto* T : {&t.T_camera_hand, &t.T_camera_object})
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c)
          s >> T->matrix()(r, c);
    if (!s || (hand != "right" && hand != "left"))
      throw std::runtime_error(file.string() + " line " + std::to_string(n) +
                               ": not a frame's truth");
    t.object = object == "-" ? "" : object;
    t.touching = touching != 0;
    t.handedness = hand == "left" ? handpose::Handedness::left : handpose::Handedness::right;
    out.push_back(std::move(t));
  }
  return out;
}

/// Writes the truths of the recorded frames, a line each, flushed; a recording without truth
/// leaves no file (an old one is removed, so that a replay does not score against it).
class TruthLog {
 public:
  explicit TruthLog(fs::path file) : file_(std::move(file)) {
    std::error_code ec;
    fs::remove(file_, ec);
  }
  /// @throws Failure (exit_io) for a write that fails
  void add(const std::optional<hs::FrameTruth>& t) {
    if (!t)
      return;
    if (!out_.is_open())
      out_.open(file_, std::ios::trunc);
    out_ << truth_line(*t) << '\n';
    out_.flush();
    if (!out_)
      die(file_.string() + ": cannot write", exit_io);
  }

 private:
  fs::path file_;
  std::ofstream out_;
};

}  // namespace track_kinect
