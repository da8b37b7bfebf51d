// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
//
// track_kinect: hand (and grasped object) pose from a depth camera, frame by frame, with a live
// view like the paper's interface (Fig. 5), JSON lines, a picture report and a summary.
//
// With no arguments it uses a connected OpenNI2 sensor if there is one, else it plays the
// built-in synthetic `ball` scene. Run `track_kinect --help` for the sources and outputs.
#include <atomic>
#include <chrono>
#include <csignal>
#include <fstream>
#include <optional>

#include <unistd.h>

#include "track_kinect/estimator.hpp"
#include "track_kinect/json.hpp"
#include "track_kinect/live_view.hpp"
#include "track_kinect/options.hpp"
#include "track_kinect/report.hpp"
#include "track_kinect/sources.hpp"
#include "track_kinect/stats.hpp"

namespace {
std::atomic<bool> g_stop{false};
}  // namespace

int main(int argc, char** argv) {
  using namespace track_kinect;
  Options o = parse(argc, argv);
  const std::unique_ptr<Source> src = make_source(o);
  const std::unique_ptr<handpose::HandPoseEstimator> est = make_estimator(o);
  std::ofstream json;
  if (!o.json.empty()) {
    json.open(o.json);
    if (!json)
      die(o.json + ": cannot write", 1);
  }
  const long total = o.max_frames >= 0 && (src->size() < 0 || o.max_frames < src->size())
                         ? o.max_frames
                         : src->size();
  std::optional<Report> report;
  if (!o.report.empty())
    report.emplace(o.report, total);
  const bool tty = isatty(STDOUT_FILENO) != 0;
  std::signal(SIGINT, [](int) { g_stop = true; });
  RunStats stats;
  Input in;
  const auto start = std::chrono::steady_clock::now();
  bool viewed = false;  // the last frame gave the fit its image
  while (!g_stop && (o.max_frames < 0 || stats.frames < o.max_frames) && src->next(in)) {
    if (in.width > 0) {
      const io::Intrinsics k = src->intrinsics();
      est->set_view(handpose::FitView{k.fx, k.fy, k.cx, k.cy, in.width, in.height});
    } else if (viewed) {
      est->set_view(std::nullopt);  // an unorganised cloud after an image: no stale view
    }
    viewed = in.width > 0;
    // A source without time stamps (files) is taken as frames 1/30 s apart.
    const handpose::FrameResult& r =
        in.stamp_s ? est->process(in.points, *in.stamp_s) : est->process(in.points);
    const long frame = stats.frames;
    stats.add(r, in);
    if (json)
      json << json_frame(frame, r, in) << '\n';
    if (report)
      report->add(frame, r, in, *est, *src);
    if (!o.quiet)
      print_progress(tty, src->describe(), frame, total, stats.fps(), r, in);
  }
  stats.print(src->describe(),
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  if (report)
    report->write(src->describe(), stats);
  return 0;
}
