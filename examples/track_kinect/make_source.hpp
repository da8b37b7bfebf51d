// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// track_kinect's choice of depth source: the one named, else a Kinect v1 through libfreenect,
// else an OpenNI2 sensor, else the synthetic scene.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "track_kinect/freenect.hpp"
#include "track_kinect/openni.hpp"
#include "track_kinect/sources.hpp"

namespace track_kinect {

inline std::unique_ptr<Source> make_source(Options& o) {
  if (o.source == "synthetic")
    return std::make_unique<SyntheticSource>(o);
  if (o.source == "ply" || o.source == "pcd" || o.source == "depth-png")
    return std::make_unique<FileSource>(o);
  std::string why;
  const std::optional<io::Intrinsics> k =
      o.intrinsics_given ? std::optional(o.depth.intrinsics) : std::nullopt;
#if HANDPOSE_HAVE_FREENECT
  if (o.source == "freenect") {
    auto s = FreenectSource::open(o.freenect_index, k, why);
    if (!s)
      die(why, exit_io);
    return s;
  }
  // No source named: a Kinect v1 if one is connected, else an OpenNI2 sensor, else the
  // synthetic scene.
  if (o.source.empty()) {
    if (auto s = FreenectSource::open(0, k, why)) {
      o.source = "freenect";
      return s;
    }
    std::fprintf(stderr, "track_kinect: %s.\n", why.c_str());
  }
#else
  if (o.source == "freenect")
    die("built without libfreenect: install libfreenect-dev (Debian) and rebuild", exit_io);
#endif
#if HANDPOSE_HAVE_OPENNI2
  if (o.source == "device" || o.source == "oni") {
    auto s = OpenNiSource::open(o.uri, o.source == "oni", k, why);
    if (!s)
      die(why, exit_io);
    return s;
  }
  // No source named: a sensor if one is connected, else the synthetic scene.
  if (auto s = OpenNiSource::open("", false, k, why)) {
    o.source = "device";
    return s;
  }
  std::fprintf(stderr,
               "track_kinect: %s.\ntrack_kinect: playing the built-in synthetic '%s' scene.\n",
               why.c_str(), o.sequence.c_str());
#else
  (void)why;
  (void)k;
  if (o.source == "device" || o.source == "oni")
    die("built without OpenNI2: install libopenni2-dev (Debian) and rebuild", exit_io);
  std::fprintf(stderr,
               "track_kinect: built without OpenNI2, no sensor; playing the built-in synthetic "
               "'%s' scene.\n",
               o.sequence.c_str());
#endif
  o.source = "synthetic";
  return std::make_unique<SyntheticSource>(o);
}

}  // namespace track_kinect
