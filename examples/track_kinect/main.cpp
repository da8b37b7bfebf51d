// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
//
// track_kinect: hand (and grasped object) pose from a depth camera, frame by frame, with a live
// view like the paper's interface (Fig. 5), JSON lines, a picture report and a summary.
//
// With no arguments it uses a Kinect v1 through libfreenect, else an OpenNI2 sensor, else it
// plays the built-in synthetic `ball` scene. Run `track_kinect --help` for the sources and outputs.
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <optional>

#include <unistd.h>

#include "track_kinect/estimator.hpp"
#include "track_kinect/freenect.hpp"
#include "track_kinect/json.hpp"
#include "track_kinect/live_view.hpp"
#include "track_kinect/make_source.hpp"
#include "track_kinect/options.hpp"
#include "track_kinect/recorders.hpp"
#include "track_kinect/report.hpp"
#include "track_kinect/sources.hpp"
#include "track_kinect/stats.hpp"

namespace {

std::atomic<bool> g_stop{false};

/// The run: frames from the source through the estimator into the outputs. A failure part way
/// still writes the report of the frames before it (their JSON lines are already written),
/// then it is thrown on.
int run(int argc, char** argv) {
  using namespace track_kinect;
  Options o = parse(argc, argv);
  const std::unique_ptr<Source> src = make_source(o);
  const std::unique_ptr<handpose::HandPoseEstimator> est = make_estimator(o);
  JsonLines json(o.json);
  const long total = o.max_frames >= 0 && (src->size() < 0 || o.max_frames < src->size())
                         ? o.max_frames
                         : src->size();
  std::optional<Report> report;
  if (!o.report.empty())
    report.emplace(o.report, total);
  std::optional<FakenectRecorder> fakenect;
  if (!o.record_fakenect.empty()) {
    try {
      fakenect.emplace(o.record_fakenect);
    } catch (const std::exception& e) {
      die(e.what(), exit_io);
    }
  }
  std::optional<OniRecorder> oni;
  if (!o.record.empty())
    oni.emplace(o.record);
  const bool tty = isatty(STDOUT_FILENO) != 0;
  for (const int sig : {SIGINT, SIGTERM})
    std::signal(sig, [](int) { g_stop = true; });
  RunStats stats;
  Input in;
  const auto start = std::chrono::steady_clock::now();
  std::optional<Failure> failed;
  try {
    bool viewed = false;  // the last frame gave the fit its image
    while (!g_stop && (o.max_frames < 0 || stats.frames < o.max_frames) && src->next(in)) {
      if (in.width > 0) {
        const io::Intrinsics k = src->intrinsics();
        est->set_view(handpose::FitView{k.fx, k.fy, k.cx, k.cy, in.width, in.height});
      } else if (viewed) {
        est->set_view(std::nullopt);  // an unorganised cloud after an image: no stale view
      }
      viewed = in.width > 0;
      const long frame = stats.frames;
      const std::string context =
          "frame " + std::to_string(frame) + (in.label.empty() ? "" : " (" + in.label + ")");
      const double time_s = in.stamp_s.value_or(static_cast<double>(frame) / 30.0);
      if (fakenect) {
        const std::vector<std::uint16_t>* raw = nullptr;
#if HANDPOSE_HAVE_FREENECT
        if (const auto* k = dynamic_cast<const FreenectSource*>(src.get()))
          raw = &k->raw();  // the sensor's own readings, unchanged
#endif
        fakenect->add(in, time_s, raw);
      }
      if (oni)
        oni->add(in, time_s, src->intrinsics());
      try {
        // A source without time stamps (files) is taken as frames 1/30 s apart.
        const handpose::FrameResult& r =
            in.stamp_s ? est->process(in.points, *in.stamp_s) : est->process(in.points);
        stats.add(r, in);
        json.write(json_frame(frame, r, in));
        if (report)
          report->add(frame, r, in, *est, *src);
        if (!o.quiet)
          print_progress(tty, src->describe(), frame, total, stats.fps(), r, in);
      } catch (...) {
        throw as_failure(std::current_exception(), context);
      }
    }
    json.close();
  } catch (...) {
    failed = as_failure(std::current_exception(), "");
  }
  stats.print(src->describe(), src->skipped(),
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  if (report) {
    try {
      report->write(src->describe(), stats);
    } catch (...) {
      if (!failed)  // the first failure is the one to tell
        failed = as_failure(std::current_exception(), "");
    }
  }
  if (failed)
    throw *failed;
  return track_kinect::exit_ok;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (...) {
    const track_kinect::Failure f = track_kinect::as_failure(std::current_exception(), "");
    std::fflush(stdout);
    std::fprintf(stderr, "track_kinect: %s\n", f.what());
    return f.code();
  }
}
