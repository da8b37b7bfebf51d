// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// track_kinect's JSON lines: one object per frame.
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include <fcntl.h>
#include <unistd.h>

#include <handpose/matching.hpp>

#include "track_kinect/failure.hpp"
#include "track_kinect/sources.hpp"

namespace track_kinect {

using handpose::state_name;

inline std::string json_string(const std::string& s) {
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

inline std::string json_number(double v) {
  if (!std::isfinite(v))
    return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

inline std::string json_matrix(const Eigen::Isometry3d& T) {
  std::string out = "[";
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c)
      out += (r || c ? ", " : "") + json_number(T.matrix()(r, c));
  }
  return out + "]";
}

inline std::string json_vector(const Eigen::Vector3d& v) {
  std::string out = "[";
  for (int k = 0; k < 3; ++k) {
    out += k ? ", " : "";
    out += json_number(v[k]);
  }
  return out + "]";
}

/// The fitted hand's fields of a track: its gesture, handedness, scale, finger states, the 21
/// keypoints [m] in the camera frame, the 26 joint angles [rad] and the fit's residuals.
inline std::string json_fitted_hand(const handpose::FittedHand& h) {
  const handpose::HandFit& f = h.fit;
  std::string s = ", \"gesture\": " + json_string(h.gesture) +
                  ", \"handedness\": " + json_string(handpose::handedness_name(f.handedness)) +
                  ", \"scale\": " + json_number(f.scale) + ", \"fingers\": {";
  static constexpr const char* names[] = {"index", "middle", "ring", "little"};
  for (std::size_t k = 0; k < 4; ++k)
    s += std::string(k ? ", " : "") + "\"" + names[k] +
         "\": " + json_string(handpose::finger_state_name(h.fingers.fingers[k]));
  s += ", \"thumb\": " + json_string(handpose::thumb_state_name(h.fingers.thumb)) +
       "}, \"keypoints\": [";
  for (std::size_t k = 0; k < f.keypoints.size(); ++k)
    s += (k ? ", " : "") + json_vector(f.keypoints[k]);
  s += "], \"joint_angles\": [";
  for (std::size_t k = 0; k < f.pose.angles.size(); ++k)
    s += (k ? ", " : "") + json_number(f.pose.angles[k]);
  const handpose::HandFitResiduals& r = f.residuals;
  return s + "], \"fit\": {\"data_rms\": " + json_number(r.data_rms) +
         ", \"model_rms\": " + json_number(r.model_rms) +
         ", \"inlier_share\": " + json_number(r.inlier_share) +
         ", \"coverage\": " + json_number(r.coverage) +
         ", \"arm_coverage\": " + json_number(r.arm_coverage) +
         ", \"energy\": " + json_number(f.energy) +
         ", \"iterations\": " + std::to_string(f.iterations) + "}";
}

inline std::string json_frame(long frame, const handpose::FrameResult& r, const Input& in) {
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
         ", \"matched_template\": " + json_string(t.matched_template) +
         (t.hand ? json_fitted_hand(*t.hand) : std::string()) +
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

/// The --json file: each line goes to the file in one write as its frame ends, so a killed
/// process leaves only whole lines, and a failed write (a full disk) is a Failure.
class JsonLines {
 public:
  /// Creates (truncates) `path`; an empty path writes nothing.
  explicit JsonLines(std::string path) : path_(std::move(path)) {
    if (path_.empty())
      return;
    fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd_ < 0)
      die(path_ + ": cannot write (" + std::strerror(errno) + ")", exit_io);
  }
  JsonLines(const JsonLines&) = delete;
  JsonLines& operator=(const JsonLines&) = delete;
  ~JsonLines() {
    if (fd_ >= 0)
      ::close(fd_);
  }

  /// Appends `line` and a newline.
  void write(std::string line) {
    if (fd_ < 0)
      return;
    line += '\n';
    for (std::size_t done = 0; done < line.size();) {
      const ssize_t n = ::write(fd_, line.data() + done, line.size() - done);
      if (n < 0 && errno == EINTR)
        continue;
      if (n <= 0)
        die(path_ + ": cannot write (" + std::strerror(n < 0 ? errno : ENOSPC) + ")", exit_io);
      done += static_cast<std::size_t>(n);
    }
  }

  /// Closes the file, reporting a failure the last writes left (as NFS reports them).
  void close() {
    if (fd_ < 0)
      return;
    const int fd = fd_;
    fd_ = -1;
    if (::close(fd) != 0)
      die(path_ + ": cannot write (" + std::strerror(errno) + ")", exit_io);
  }

 private:
  std::string path_;
  int fd_ = -1;
};

}  // namespace track_kinect
