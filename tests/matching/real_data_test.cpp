// SPDX-License-Identifier: BSD-3-Clause
// The whole pipeline on real sensor frames (../shared/data/real, see SOURCES.md), with the
// built-in synthetic templates.
#include <algorithm>
#include <fstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <handpose/matching.hpp>
#include <handpose/synth.hpp>
#include <common/manifest.hpp>
#include <io/depth.hpp>
#include <support/catch.hpp>
#include <support/data.hpp>
#include <support/pcd.hpp>

namespace io = handpose::io;
namespace ht = handpose::test;

namespace {

handpose::TemplateSet paper_gestures() {
  handpose::TemplateSet set;
  for (const auto& t : handpose::synth::make_templates().templates) {
    if (t.name == "palm" || t.name == "gun" || t.name == "fist")
      set.add(t);
  }
  return set;
}

// NYU test frame 1 (SOURCES.md: the encoding and the dataset's intrinsics; 2 m is its clipped
// background).
io::DepthCloud nyu_frame1() {
  io::DepthParams dp;
  dp.encoding = io::DepthEncoding::nyu;
  dp.intrinsics = {588.036865, 587.075073, 320.0, 240.0};
  dp.max_depth = 2.0;
  return io::depth_to_cloud(io::read_png(ht::real_data("nyu_hand/depth_1_0000001.png")), dp);
}

// No wall is in view there, so no plane is removed.
handpose::EstimatorParams nyu_params() {
  handpose::EstimatorParams ep;
  ep.planes.max_planes = 0;
  ep.matcher.seed = 1;
  return ep;
}

}  // namespace

TEST_CASE("the NYU Kinect frame of an open hand held before the body is a palm",
          "[matching][real]") {
  // No wall is in view (NYU clips its background at 2 m): with no plane to remove, the hand is
  // the cluster nearest the camera among the large ones, not the larger body behind it.
  const auto cloud = nyu_frame1();
  handpose::EstimatorParams ep = nyu_params();
  ep.matcher.num_threads = 2;
  handpose::HandPoseEstimator est(paper_gestures(), ep);
  const auto& r = est.process(cloud.points);
  const handpose::Track* hand = r.track("hand");
  REQUIRE(hand != nullptr);
  CHECK(hand->template_name == "palm");
  // On the hand: the matched palm's centre lies at the hand's depth (731-820 mm), not on the
  // body (1-1.3 m).
  const Eigen::Vector3d c = hand->T_camera_model.translation();
  CHECK(c.z() > 0.70);
  CHECK(c.z() < 0.85);
  CHECK(hand->rmse < 0.008);
}

namespace {

// NYU test frame 1's 14 labelled joints (nyu_test_groundtruth_label.txt line 1: u, v [px],
// d [mm] each), in the camera frame with y down [m] (SOURCES.md: the decoding and intrinsics).
std::vector<Eigen::Vector3d> nyu_frame1_joints() {
  std::ifstream in(ht::real_data("nyu_hand/nyu_test_groundtruth_label.txt"));
  REQUIRE(in.good());
  std::vector<Eigen::Vector3d> joints;
  for (int j = 0; j < 14; ++j) {
    double u = 0.0, v = 0.0, d = 0.0;
    REQUIRE(in >> u >> v >> d);
    const double z = d / 1000.0;
    joints.emplace_back((u - 320.0) * z / 588.036865, (v - 240.0) * z / 587.075073, z);
  }
  return joints;
}

// The fitted keypoint standing for NYU joint j, in the community's reading of the 14 (pinky,
// ring, middle, index: tip, mid; thumb tip, mid, root; two wrist points; the palm's centre):
// mid = PIP, thumb mid / root = IP / MCP, both wrist points = the wrist, the palm's centre =
// halfway from the wrist to the middle MCP.
Eigen::Vector3d nyu_joint(const handpose::HandFit& fit, int j) {
  static constexpr const char* order[11] = {"little_tip", "little_pip", "ring_tip",  "ring_pip",
                                            "middle_tip", "middle_pip", "index_tip", "index_pip",
                                            "thumb_tip",  "thumb_ip",   "thumb_mcp"};
  const auto at = [&](std::string_view name) {
    const auto& names = handpose::keypoint_names();
    const auto k = std::find(names.begin(), names.end(), name) - names.begin();
    REQUIRE(k < handpose::keypoint_count);
    return fit.keypoints[static_cast<std::size_t>(k)];
  };
  if (j < 11)
    return at(order[j]);
  if (j < 13)
    return at("wrist");
  return 0.5 * (at("wrist") + at("middle_mcp"));
}

// The NYU frame's fitted hand against its labelled joints: the mean error [m] of the five
// fingertips and of the 14 joints; with `view`, the camera's as track_kinect gives it.
std::pair<double, double> nyu_errors(bool view) {
  const auto cloud = nyu_frame1();
  handpose::HandPoseEstimator est(paper_gestures(), nyu_params());
  if (view)
    est.set_view(handpose::FitView{588.036865, 587.075073, 320.0, 240.0, 640, 480});
  const handpose::Track* hand = est.process(cloud.points).track("hand");
  REQUIRE(hand != nullptr);
  REQUIRE(hand->hand.has_value());
  CHECK(hand->hand->gesture == "palm");
  const auto truth = nyu_frame1_joints();
  double tips = 0.0, all = 0.0;
  for (int j = 0; j < 14; ++j) {
    const double e = (nyu_joint(hand->hand->fit, j) - truth[static_cast<std::size_t>(j)]).norm();
    all += e;
    if (j == 0 || j == 2 || j == 4 || j == 6 || j == 8)
      tips += e;
  }
  return {tips / 5.0, all / 14.0};
}

}  // namespace

TEST_CASE("the NYU frame's fitted hand lies on its labelled joints", "[matching][real][fit]") {
  // The bar: the five fingertips within 20 mm on average, the 14 joints within 25 mm.
  const auto [tips, joints] = nyu_errors(false);
  CHECK(tips < 0.020);
  CHECK(joints < 0.025);
}

TEST_CASE("the NYU frame with the camera's view: the forearm on the arm outside the hand's cluster",
          "[matching][real][fit]") {
  // With the view the forearm is sampled; the hand's cluster holds no arm (it runs back to the
  // body), and the forearm's samples are measured against the frame's depth on their lines
  // of sight too (HandFitter::set_depth), and the hand's samples off its silhouette pay their
  // gaps (background_spacings: 17.4 and 26.0 mm without). Both meet the bar. Without
  // the frame's depth the fit shrank to scale 0.8: 32.9 and 45.9 mm.
  const auto [tips, joints] = nyu_errors(true);
  CHECK(tips < 0.020);
  CHECK(joints < 0.025);
}

namespace {

// The SR305 open-palm frames (a coded-light sensor 0.5-0.6 m from the person), each through a
// fresh estimator: how many of the 8 give a palm, with the crop and geodesic front as set.
// `fitted`: the track's label (the fitted hand's gesture), else the template's.
int sr305_palms(double crop_extent, bool geodesic, bool fitted = true) {
  io::DepthParams dp;
  dp.scale = 0.000125;  // SOURCES.md: depth_mm = value x 0.125
  dp.intrinsics = {476.007, 476.007, 313.683, 242.755};
  int palms = 0;
  for (const int f : {30, 50, 70, 90, 110, 130, 150, 170}) {
    const auto cloud = io::depth_to_cloud(
        io::read_png(ht::real_data("sr305_gestures/20210326-230536/" + std::to_string(f) + ".png")),
        dp);
    handpose::EstimatorParams ep;
    ep.planes.max_planes = 0;  // no wall or table in view
    ep.matcher.seed = 1;
    ep.matcher.num_threads = 2;
    ep.matcher.clusters.crop_extent = crop_extent;
    ep.matcher.clusters.crop_geodesic = geodesic;
    handpose::HandPoseEstimator est(paper_gestures(), ep);
    const handpose::Track* hand = est.process(cloud.points).track("hand");
    if (hand == nullptr)
      continue;  // the fit found no hand there (FitStageParams::min_inlier_share)
    palms += (fitted ? hand->template_name : hand->matched_template) == "palm" ? 1 : 0;
  }
  return palms;
}

}  // namespace

TEST_CASE("the SR305 open-palm frames: a hand before the body at its depth is found in front",
          "[matching][real][slow]") {
  // In most frames the hand and the body behind it form one cluster 0.5-0.66 m wide. A
  // cluster wider than a hand is searched on its fronts (ClusterParams::crop_extent,
  // crop_radius, crop_geodesic): the points around its point nearest the camera, and around
  // its geodesic extremity. Without them, fewer templates find it: the next test. The fitted
  // hand, on the front the templates chose, is a palm too.
  CHECK(sr305_palms(0.45, true) == 8);
  CHECK(sr305_palms(0.45, true, false) == 8);
  handpose::EstimatorParams bad;
  bad.matcher.clusters.crop_radius = 0.0;
  CHECK_THROWS_WITH(handpose::HandPoseEstimator(paper_gestures(), bad), Contains("crop_radius"));
}

TEST_CASE("the SR305 open-palm frames: as one cluster or on the nearest front alone, fewer",
          "[matching][real][slow]") {
  // By the templates: as one cluster, 5 of the 8 are a palm (3 before the gesture templates shared
  // their score box, ScoreParams::shared_box); with the nearest point's front alone, 6 (frame 50
  // holds the arm out sideways, frame 170 reaches down from above: their nearest points are on
  // the body and the arm).
  CHECK(sr305_palms(0.45, false, false) <= 6);
  CHECK(sr305_palms(0.0, true, false) <= 5);
}

namespace {

// A real scene without a hand, as track_kinect reads it: a depth image with its intrinsics,
// or an organised PCD whose intrinsics come from where its points lie.
struct Scene {
  std::vector<Eigen::Vector3f> points;
  handpose::FitView view;
};

Scene depth_scene(const std::string& file, double scale) {
  io::DepthParams dp;
  dp.scale = scale;
  const auto image = io::read_png(ht::real_data(file));
  const auto cloud = io::depth_to_cloud(image, dp);
  const auto& k = dp.intrinsics;
  return {cloud.points, {k.fx, k.fy, k.cx, k.cy, image.width, image.height}};
}

Scene pcd_scene(const std::string& file) {
  auto pcd = ht::read_pcd(ht::real_data(file));
  const auto k = io::organised_intrinsics(pcd.points, pcd.width, pcd.height);
  REQUIRE(k.has_value());
  return {std::move(pcd.points),
          {k->fx, k->fy, k->cx, k->cy, static_cast<int>(pcd.width), static_cast<int>(pcd.height)}};
}

}  // namespace

TEST_CASE("real scenes without a hand: no hand track, and no new search every frame",
          "[matching][real]") {
  // The person before a wall (no hand held out), the TUM office desk, PCL's office and a table
  // with two boxes (three frames). Each has clusters the templates match with a few
  // millimetres of RMSE, but the fitted hand leaves 30-55% of their points unexplained
  // (FitStageParams::min_inlier_share). PCL's mug and carton tabletops are not here: a fist
  // explains them (README, known gaps).
  const std::string grabber = "pcl_test/grabber_sequences/pcd/frame_20121214T1422";
  std::vector<std::pair<std::string, Scene>> scenes;
  scenes.emplace_back("depth.png", depth_scene("open3d_testdata/depth.png", 0.001));
  scenes.emplace_back("TUM_depth.png", depth_scene("open3d_testdata/TUM_depth.png", 0.0002));
  scenes.emplace_back("office1.pcd", pcd_scene("pcl_test/office1.pcd"));
  for (const char* f : {"55.814212.pcd", "56.068683.pcd", "56.332395.pcd"})
    scenes.emplace_back(f, pcd_scene(grabber + f));
  for (const auto& [name, scene] : scenes) {
    INFO(name);
    handpose::EstimatorParams ep;
    ep.matcher.seed = 1;
    ep.matcher.num_threads = 2;
    handpose::HandPoseEstimator est(paper_gestures(), ep);
    est.set_view(scene.view);
    const auto& first = est.process(scene.points);
    CHECK(first.track("hand") == nullptr);
    CHECK(first.state == handpose::TrackState::empty);
    CHECK(first.cluster_count > 0);
  }
}

TEST_CASE("after a search that found no hand, the next retry_frames frames search nothing",
          "[matching][real]") {
  // PCL's office, then a real hand (the first palm of the ASL set): the hand is found only
  // once retry_frames frames have passed.
  const Scene office = pcd_scene("pcl_test/office1.pcd");
  const auto frames =
      handpose::examples::read_manifest(ht::real_data("asl_kinect_dev/manifest.tsv"));
  const auto palm =
      std::find_if(frames.begin(), frames.end(), [](const auto& f) { return f.label == "palm"; });
  REQUIRE(palm != frames.end());
  const auto image = io::read_png(palm->path);
  const auto hand = io::depth_to_cloud(image, palm->depth);
  const auto& k = palm->depth.intrinsics;
  handpose::EstimatorParams ep;
  ep.matcher.seed = 1;
  ep.matcher.num_threads = 2;
  ep.matcher.fit.retry_frames = 2;
  handpose::HandPoseEstimator est(paper_gestures(), ep);
  est.set_view(office.view);
  CHECK(est.process(office.points).tracks.empty());
  est.set_view(handpose::FitView{k.fx, k.fy, k.cx, k.cy, image.width, image.height});
  for (int frame = 1; frame <= 3; ++frame) {
    INFO("frame " << frame);
    const auto& r = est.process(hand.points);
    if (frame <= ep.matcher.fit.retry_frames) {
      CHECK(r.tracks.empty());
      CHECK(r.state == handpose::TrackState::empty);
    } else {
      CHECK(r.track("hand") != nullptr);
    }
  }
}
