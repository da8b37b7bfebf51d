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
#include "track_kinect/report_view.hpp"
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
    chosen_.push_back(hand != nullptr ? hand->template_name : "");
    matched_.push_back(hand != nullptr ? hand->matched_template : "");
    truth_.push_back(!in.truth            ? ""
                     : in.truth->touching ? "hand_" + in.truth->object
                                          : in.truth->gesture);
    states_.push_back(handpose::state_name(r.state));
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
    std::vector<int> winner(matched_.size(), -1);
    for (auto& [name, v] : probabilities_) {
      v.resize(static_cast<std::size_t>(stats.frames), std::numeric_limits<double>::quiet_NaN());
      for (std::size_t f = 0; f < matched_.size(); ++f)
        winner[f] = matched_[f] == name ? static_cast<int>(ps.size()) : winner[f];
      ps.push_back({name, v});
    }
    ex::write_svg_heatmap((dir_ / "probabilities.svg").string(),
                          "Probability of each hand template", ps, winner);
    std::vector<ex::TimelineRow> rows{{"gesture", chosen_}};
    if (std::any_of(truth_.begin(), truth_.end(), [](const auto& t) { return !t.empty(); }))
      rows.push_back({"truth", truth_});
    rows.push_back({"state", states_});
    ex::write_svg_timeline((dir_ / "timeline.svg").string(),
                           "Frame by frame: the hand's gesture, the truth, the state", rows);
    const double n = stats.divisor();
    std::ofstream html(dir_ / "index.html");
    html << "<!doctype html><meta charset=\"utf-8\"><title>handpose report</title>\n"
         << "<style>body{font-family:sans-serif;max-width:1400px;margin:2em auto}"
            "img{margin:4px;border:1px solid #ccc}figure{display:inline-block;margin:6px}"
            "</style>\n"
         << "<h1>handpose track_kinect</h1><p>" << ex::svg_escape(what) << ": " << stats.frames
         << " frames, " << ex::sig3(stats.fps()) << " fps; per frame planes "
         << ex::sig3(stats.sum_planes / n) << " ms, clusters " << ex::sig3(stats.sum_clusters / n)
         << " ms, matching " << ex::sig3(stats.sum_matching / n) << " ms.</p>\n";
    const auto& accuracy = stats.accuracy;
    if (accuracy.frames > 0) {
      html << "<p>Best template right in " << ex::sig3(100.0 * accuracy.gesture_accuracy())
           << "% of frames; hand error median " << ex::sig3(ex::percentile(accuracy.rot_deg, 0.5))
           << " deg / " << ex::sig3(ex::percentile(accuracy.trans_mm, 0.5)) << " mm.</p>\n";
    }
    html << "<img src=\"timeline.svg\"><br><img src=\"probabilities.svg\"><br>"
            "<img src=\"rmse.svg\">\n<h2>Snapshots</h2>"
            "<p>The tracked hand (and object) magnified, the whole frame beside it: the "
            "clustered cloud (clusters tinted, background grey), the matched templates in green, "
            "the fitted hand's skeleton in red.</p>\n";
    for (const auto& s : snapshots_)
      html << "<figure><img src=\"" << s.crop << "\"><img src=\"" << s.full
           << "\" width=\"213\"><figcaption>frame " << s.frame << ": " << ex::svg_escape(s.caption)
           << "</figcaption></figure>\n";
    if (!views_.empty()) {
      write_views(dir_.string(), views_);
      html << "<h2>3-D view</h2><p>The snapshot frames' tracked points (blue), matched "
              "templates (green) and fitted skeleton (red).</p>\n<div id=\"view3d-frames\">"
              "</div><canvas id=\"view3d\" width=\"900\" height=\"600\"></canvas>\n"
              "<script src=\"views.js\"></script><script src=\"view.js\"></script>\n";
    }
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

  /// The clustered cloud with the matched templates and the fitted skeleton drawn over it:
  /// the tracked things magnified (frame_NNNNN.png) and the whole frame (frame_NNNNN_full.png).
  void snapshot(long frame, const handpose::FrameResult& r, const Input& in,
                const handpose::HandPoseEstimator& est, const Source& src) {
    const io::Intrinsics k = src.intrinsics();
    const int w = in.width > 0 ? in.width : 640, h = in.height > 0 ? in.height : 480;
    const auto draw = [&](io::Canvas& canvas) {
      io::draw_cloud(canvas, in.points, k, est.background().remaining, est.clusters().labels, 0.4,
                     3.0);
      for (const auto& t : r.tracks) {
        if (const handpose::Template* tpl = est.matcher().templates().find(t.matched_template))
          io::draw_template(canvas, tpl->cloud, t.T_camera_model, k);
        if (t.hand)
          io::draw_skeleton(canvas, t.hand->fit.keypoints, k);
      }
    };
    // The box of the matched templates and the fitted keypoints in the image (the hand, not
    // its arm), a margin round it, magnified to about 480 px.
    double lo_u = 1e300, lo_v = 1e300, hi_u = -1e300, hi_v = -1e300;
    const auto extend = [&](const Eigen::Vector3d& p) {
      double u = 0, v = 0;
      if (io::image_pixel(p, k, u, v)) {
        lo_u = std::min(lo_u, u), hi_u = std::max(hi_u, u);
        lo_v = std::min(lo_v, v), hi_v = std::max(hi_v, v);
      }
    };
    for (const auto& t : r.tracks) {
      if (const handpose::Template* tpl = est.matcher().templates().find(t.matched_template))
        for (const auto& q : tpl->cloud)
          extend(t.T_camera_model * q.template cast<double>());
      if (t.hand)
        for (const auto& q : t.hand->fit.keypoints)
          extend(q);
    }
    char name[64];
    std::snprintf(name, sizeof name, "frame_%05ld", frame);
    Snapshot shot{frame, std::string(name) + ".png", std::string(name) + "_full.png", ""};
    for (const auto& t : r.tracks)
      shot.caption += (shot.caption.empty() ? "" : ", ") + t.role + " " + t.template_name;
    io::Canvas full(w, h);
    draw(full);
    if (hi_u >= lo_u) {
      const double margin = 0.2 * std::max(hi_u - lo_u, hi_v - lo_v) + 8;
      lo_u -= margin, lo_v -= margin, hi_u += margin, hi_v += margin;
      const double zoom = std::clamp(480.0 / std::max(hi_u - lo_u, hi_v - lo_v), 1.0, 8.0);
      io::Canvas crop(static_cast<int>((hi_u - lo_u) * zoom),
                      static_cast<int>((hi_v - lo_v) * zoom), lo_u, lo_v, zoom);
      draw(crop);
      write(shot.crop, crop);
    } else {
      shot.crop = shot.full;  // nothing tracked: the whole frame only
    }
    write(shot.full, full);
    snapshots_.push_back(shot);
    if (View3d v = view_of(frame, r, in, est); !v.cloud.empty())
      views_.push_back(std::move(v));
  }

  /// The 3-D view of a frame: the tracked clusters' points (at most 4000), the matched
  /// templates placed (at most 2000 points each) and the fitted skeleton.
  static View3d view_of(long frame, const handpose::FrameResult& r, const Input& in,
                        const handpose::HandPoseEstimator& est) {
    View3d v;
    v.frame = frame;
    const auto add = [](std::vector<float>& out, const Eigen::Vector3d& p) {
      out.insert(out.end(),
                 {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())});
    };
    const auto& rem = est.background().remaining;
    const auto& labels = est.clusters().labels;
    std::vector<std::uint32_t> tracked;
    for (std::size_t i = 0; i < rem.size() && i < labels.size(); ++i) {
      if (std::any_of(r.tracks.begin(), r.tracks.end(),
                      [&](const auto& t) { return t.cluster >= 0 && labels[i] == t.cluster; }))
        tracked.push_back(rem[i]);
    }
    const std::size_t stride = tracked.size() / 4000 + 1;
    for (std::size_t i = 0; i < tracked.size(); i += stride)
      add(v.cloud, in.points[tracked[i]].cast<double>());
    for (const auto& t : r.tracks) {
      if (const handpose::Template* tpl = est.matcher().templates().find(t.matched_template)) {
        const std::size_t step = tpl->cloud.size() / 2000 + 1;
        for (std::size_t i = 0; i < tpl->cloud.size(); i += step)
          add(v.model, t.T_camera_model * tpl->cloud[i].cast<double>());
      }
      if (t.hand && v.skeleton.empty())
        for (const auto& q : t.hand->fit.keypoints)
          add(v.skeleton, q);
    }
    return v;
  }
  void write(const std::string& name, const io::Canvas& c) const {
    try {
      io::write_png((dir_ / name).string(), c.width, c.height, 3, c.rgb);
    } catch (const std::runtime_error& e) {
      die(e.what(), exit_io);
    }
  }

  fs::path dir_;
  long total_;
  std::vector<long> snapshot_at_;
  std::vector<double> hand_rmse_, object_rmse_;               ///< [mm] per frame, NaN: none
  std::map<std::string, std::vector<double>> probabilities_;  ///< hand candidates per frame
  /// Per frame: the hand's label and best template, the truth's label ("" where none), the state.
  std::vector<std::string> chosen_, matched_, truth_, states_;
  struct Snapshot {
    long frame = 0;
    std::string crop, full, caption;
  };
  std::vector<Snapshot> snapshots_;
  std::vector<View3d> views_;  ///< the snapshot frames in 3-D
};

}  // namespace track_kinect
