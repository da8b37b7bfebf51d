// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// track_kinect's picture report: RMSE and probabilities over time, snapshots, index.html.
#pragma once

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <string>
#include <system_error>
#include <vector>

#include <handpose/matching.hpp>

#include "common/report.hpp"
#include "io/snapshot.hpp"
#include "track_kinect/options.hpp"
#include "track_kinect/sources.hpp"
#include "track_kinect/stats.hpp"

namespace track_kinect {

/// The report written into a folder: frame by frame it keeps the chosen templates' RMSE, the
/// hand candidates' probabilities and a few snapshots; write() adds the plots and index.html.
class Report {
 public:
  /// Creates `dir` (exits when it cannot); `total` frames are expected (-1: unknown, live).
  Report(std::string dir, long total) : dir_(std::move(dir)), total_(total) {
    std::error_code ec;
    fs::create_directories(dir_, ec);
    if (ec)
      die(dir_.string() + ": cannot create (" + ec.message() + ")", exit_io);
    // Snapshot frames: five spread over a known length, else every 30th.
    if (total_ > 0) {
      for (int k = 0; k < 5; ++k)
        snapshot_at_.push_back((total_ - 1) * k / 4);
    }
  }

  /// Keeps frame `frame`'s numbers, and its snapshot when it is one of the chosen frames.
  void add(long frame, const handpose::FrameResult& r, const Input& in,
           const handpose::HandPoseEstimator& est, const Source& src) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const handpose::Track* hand = r.track("hand");
    const handpose::Track* object = r.track("object");
    hand_rmse_.push_back(hand != nullptr ? hand->rmse * 1e3 : nan);
    object_rmse_.push_back(object != nullptr ? object->rmse * 1e3 : nan);
    for (auto& [name, v] : probabilities_)
      v.resize(static_cast<std::size_t>(frame), nan);
    if (hand != nullptr) {
      for (const auto& c : hand->candidates) {
        auto& v = probabilities_[c.template_name];
        v.resize(static_cast<std::size_t>(frame), nan);
        v.push_back(c.probability);
      }
    }
    if (want_snapshot(frame))
      snapshot(frame, r, in, est, src);
  }

  /// Writes the plots and index.html for a run on `what` (a Failure when it cannot).
  void write(const std::string& what, const RunStats& stats) {
    try {
      write_pages(what, stats);
    } catch (const std::runtime_error& e) {
      die(e.what(), exit_io);  // the writers name the file
    }
  }

 private:
  void write_pages(const std::string& what, const RunStats& stats) {
    namespace ex = handpose::examples;
    ex::write_svg_plot((dir_ / "rmse.svg").string(), "RMSE of the chosen template", "RMSE [mm]",
                       {{"hand", hand_rmse_}, {"object", object_rmse_}});
    std::vector<ex::Series> ps;
    for (auto& [name, v] : probabilities_) {
      v.resize(static_cast<std::size_t>(stats.frames), std::numeric_limits<double>::quiet_NaN());
      ps.push_back({name, v});
    }
    ex::write_svg_plot((dir_ / "probabilities.svg").string(), "Probability of each hand template",
                       "p", ps);
    const double n = stats.divisor();
    std::ofstream html(dir_ / "index.html");
    html << "<!doctype html><meta charset=\"utf-8\"><title>handpose report</title>\n"
         << "<style>body{font-family:sans-serif;max-width:1400px;margin:2em auto}"
            "img{margin:4px;border:1px solid #ccc}</style>\n"
         << "<h1>handpose track_kinect</h1><p>" << ex::svg_escape(what) << ": " << stats.frames
         << " frames, " << stats.fps() << " fps; per frame planes " << stats.sum_planes / n
         << " ms, clusters " << stats.sum_clusters / n << " ms, matching " << stats.sum_matching / n
         << " ms.</p>\n";
    const auto& accuracy = stats.accuracy;
    if (accuracy.frames > 0) {
      html << "<p>Best template right in " << 100.0 * accuracy.gesture_accuracy()
           << "% of frames; hand error median " << ex::percentile(accuracy.rot_deg, 0.5)
           << " deg / " << ex::percentile(accuracy.trans_mm, 0.5) << " mm.</p>\n";
    }
    html << "<img src=\"rmse.svg\"><img src=\"probabilities.svg\">\n<h2>Snapshots</h2>"
            "<p>The clustered cloud (clusters tinted, background grey) with the matched "
            "templates in green.</p>\n";
    for (const auto& s : snapshots_)
      html << "<figure style=\"display:inline-block\"><img src=\"" << s << "\" width=\"480\">"
           << "<figcaption>" << s << "</figcaption></figure>\n";
    html.flush();
    if (!html)
      die((dir_ / "index.html").string() + ": cannot write", exit_io);
    std::printf("  report: %s\n", (dir_ / "index.html").string().c_str());
  }

  [[nodiscard]] bool want_snapshot(long f) const {
    if (total_ > 0)
      return std::find(snapshot_at_.begin(), snapshot_at_.end(), f) != snapshot_at_.end();
    return f % 30 == 0 && f <= 30 * 11;
  }

  /// The clustered cloud with the matched templates drawn over it, as frame_NNNNN.png.
  void snapshot(long frame, const handpose::FrameResult& r, const Input& in,
                const handpose::HandPoseEstimator& est, const Source& src) {
    const io::Intrinsics k = src.intrinsics();
    io::Canvas canvas(640, 480);
    io::draw_cloud(canvas, in.points, k, est.background().remaining, est.clusters().labels, 0.4,
                   3.0);
    for (const auto& t : r.tracks) {
      if (const handpose::Template* tpl = est.matcher().templates().find(t.matched_template))
        io::draw_template(canvas, tpl->cloud, t.T_camera_model, k);
      if (t.hand)
        io::draw_skeleton(canvas, t.hand->fit.keypoints, k);
    }
    char name[64];
    std::snprintf(name, sizeof name, "frame_%05ld.png", frame);
    try {
      io::write_png((dir_ / name).string(), canvas.width, canvas.height, 3, canvas.rgb);
    } catch (const std::runtime_error& e) {
      die(e.what(), exit_io);
    }
    snapshots_.push_back(name);
  }

  fs::path dir_;
  long total_;
  std::vector<long> snapshot_at_;
  std::vector<double> hand_rmse_, object_rmse_;               ///< [mm] per frame, NaN: none
  std::map<std::string, std::vector<double>> probabilities_;  ///< hand candidates per frame
  std::vector<std::string> snapshots_;
};

}  // namespace track_kinect
