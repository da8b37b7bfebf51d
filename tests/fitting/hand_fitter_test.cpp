// SPDX-License-Identifier: BSD-3-Clause
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <handpose/fitting.hpp>
#include <handpose/synth.hpp>
#include <support/catch.hpp>

using handpose::Dof;
using handpose::Handedness;
using handpose::HandFit;
using handpose::HandFitStart;
using handpose::HandFitter;
using handpose::HandModel;
using handpose::HandPose;

namespace {

/// The bone a joint of HandJoints rides on.
int joint_bone(int finger, int joint) {
  return joint == 0 ? handpose::palm_bone : handpose::finger_bone(finger, joint - 1);
}
int thumb_joint_bone(int joint) {
  return joint == 0 ? handpose::palm_bone : handpose::thumb_bone(joint - 1);
}
bool moves(int bone, Dof d) {
  const auto b = handpose::bone_dofs(bone);
  return std::find(b.dofs.begin(), b.dofs.begin() + b.count, d) != b.dofs.begin() + b.count;
}

/// A hand rendered by the ideal camera at `T`: the cloud and the hand's and arm's indices.
struct Rendered {
  std::vector<Eigen::Vector3f> points;
  std::vector<std::uint32_t> indices;
};
Rendered render(const HandModel& model, const HandPose& pose, const Eigen::Isometry3d& T) {
  const handpose::synth::DepthCamera cam = handpose::synth::DepthCamera{}.ideal();
  auto f = cam.render(handpose::synth::hand_primitives(model, pose, true).transformed(T), 1);
  Rendered r{f.points, f.indices_of(handpose::synth::Label::hand)};
  const auto arm = f.indices_of(handpose::synth::Label::arm);
  r.indices.insert(r.indices.end(), arm.begin(), arm.end());
  return r;
}

Eigen::Isometry3d view(double distance) {
  Eigen::Isometry3d T = handpose::synth::canonical_view(distance);
  T.rotate(Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.3, 1.0, 0.2).normalized()));
  return T;
}

/// Median keypoint error [m] of a fit against the truth.
double median_error(const HandFit& fit, const HandModel& truth_model, const HandPose& truth,
                    const Eigen::Isometry3d& T) {
  const auto k = truth_model.joints(truth).transformed(T).keypoints();
  std::vector<double> e;
  for (std::size_t i = 0; i < k.size(); ++i)
    e.push_back((fit.keypoints[i] - k[i]).norm());
  std::nth_element(e.begin(), e.begin() + 10, e.end());
  return e[10];
}

}  // namespace

TEST_CASE("HandModel::kinematics: each DoF's axis and pivot are how the joints move", "[fitting]") {
  const HandPose pose = HandPose::named("approach_2");  // every angle inside its limits
  REQUIRE(pose.violations().empty());
  for (const Handedness hand : {Handedness::right, Handedness::left}) {
    const HandModel model({}, handpose::JointLimits::standard(), hand);
    const auto k = model.kinematics(pose);
    CHECK(k.joints.thumb[3].isApprox(model.joints(pose).thumb[3]));
    for (int d = 0; d < handpose::dof_count; ++d) {
      const Dof dof = static_cast<Dof>(d);
      constexpr double h = 1e-6;
      HandPose plus = pose, minus = pose;
      plus[dof] += h;
      minus[dof] -= h;
      const auto jp = model.joints(plus), jm = model.joints(minus);
      const auto i = static_cast<std::size_t>(d);
      const auto expect = [&](const Eigen::Vector3d& p, int bone) -> Eigen::Vector3d {
        return moves(bone, dof) ? Eigen::Vector3d(k.axis[i].cross(p - k.pivot[i]))
                                : Eigen::Vector3d::Zero();
      };
      for (std::size_t f = 0; f < 4; ++f) {
        for (std::size_t j = 0; j < 4; ++j) {
          const Eigen::Vector3d fd = (jp.fingers[f][j] - jm.fingers[f][j]) / (2 * h);
          const auto want =
              expect(k.joints.fingers[f][j], joint_bone(static_cast<int>(f), static_cast<int>(j)));
          INFO(handpose::dof_name(dof) << " finger " << f << " joint " << j);
          CHECK((fd - want).norm() < 1e-6);
        }
      }
      for (std::size_t j = 0; j < 4; ++j) {
        const Eigen::Vector3d fd = (jp.thumb[j] - jm.thumb[j]) / (2 * h);
        INFO(handpose::dof_name(dof) << " thumb joint " << j);
        CHECK((fd - expect(k.joints.thumb[j], thumb_joint_bone(static_cast<int>(j)))).norm() <
              1e-6);
      }
      const Eigen::Vector3d fd = (jp.elbow - jm.elbow) / (2 * h);
      INFO(handpose::dof_name(dof) << " elbow");
      CHECK((fd - expect(k.joints.elbow, handpose::forearm_bone)).norm() < 1e-6);
    }
  }
}

TEST_CASE("HandFitter: the analytic Jacobian is the residuals' derivative", "[fitting]") {
  const HandModel model;
  const HandPose truth = HandPose::named("approach_2");
  const Eigen::Isometry3d T = view(0.7);
  const Rendered r = render(model, truth, T);
  HandFitter fitter(model);
  // Also with the camera's view and the frame's depth: the forearm's samples, each measured
  // against its nearest data point or the frame's point on its line of sight.
  const bool with_depth = GENERATE(false, true);
  INFO("with the view and depth: " << with_depth);
  if (with_depth) {
    const handpose::synth::DepthCamera cam;
    const handpose::FitView v{cam.fx, cam.fy, cam.cx, cam.cy, cam.width, cam.height};
    fitter.set_view(v);
    fitter.set_depth(handpose::DepthImage::of(r.points, v));
  }
  // A state off the truth, so that residuals are not all zero: every angle moved inside its
  // limits, the hand shifted, turned and scaled.
  HandFitStart at{HandPose::blend(truth, HandPose::named("approach_3"), 0.4), T, 1.07};
  at.T_camera_hand.pretranslate(Eigen::Vector3d(0.004, -0.003, 0.006));
  at.T_camera_hand.rotate(Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitX()));
  (void)fitter.fit(r.points, r.indices, at);  // gathers the points
  HandFitter::Linearisation lin;
  fitter.linearise(at, lin);
  REQUIRE(lin.rows.size() > 200);
  for (int k = 0; k < handpose::fit_param_count; ++k) {
    constexpr double h = 1e-6;
    const auto moved = [&](double sign) {
      HandFitStart s = at;
      if (k < 3) {
        const Eigen::Matrix3d dR =
            Eigen::AngleAxisd(sign * h, Eigen::Vector3d::Unit(k)).toRotationMatrix();
        s.T_camera_hand.linear() = dR * at.T_camera_hand.linear();
      } else if (k < 6) {
        s.T_camera_hand.translation()[k - 3] += sign * h;
      } else if (k == 6) {
        s.scale += sign * h;
      } else {
        s.pose.angles[static_cast<std::size_t>(k - 7)] += sign * h;
      }
      return fitter.residuals_with(s, at);
    };
    const std::vector<double> plus = moved(1.0), minus = moved(-1.0);
    REQUIRE(plus.size() == lin.rows.size());
    double worst = 0.0;
    for (std::size_t i = 0; i < plus.size(); ++i)
      worst = std::max(worst, std::abs((plus[i] - minus[i]) / (2 * h) - lin.rows[i](k)));
    INFO("parameter " << k);
    CHECK(worst < 1e-5);
  }
}

TEST_CASE("HandFitter recovers a hand's pose and scale from a start near it", "[fitting]") {
  for (const double size : {0.9, 1.0, 1.15}) {
    handpose::HandDimensions dims;
    dims.scale = size;
    const HandModel truth_model(dims);
    const HandPose truth = HandPose::named("gun");
    const Eigen::Isometry3d T = view(0.7);
    const Rendered r = render(truth_model, truth, T);
    HandFitter fitter;
    HandFitStart start{HandPose::blend(truth, HandPose::named("palm"), 0.3), T, 1.0};
    start.T_camera_hand.pretranslate(Eigen::Vector3d(0.01, 0.005, 0.01));
    const HandFit fit = fitter.fit(r.points, r.indices, start);
    INFO("hand size " << size);
    REQUIRE(fit.ok());
    CHECK(fit.pose.violations().empty());
    CHECK(std::abs(fit.scale - size) < 0.03);
    CHECK(median_error(fit, truth_model, truth, T) < 0.005);
    CHECK(fit.residuals.data_rms < 0.002);
    CHECK(fit.residuals.coverage > 0.9);
    CHECK(handpose::gesture_of(handpose::finger_states(fitter.model(), fit.pose)) == "gun");
  }
}

TEST_CASE(
    "HandFitter with the frame's depth: a forearm on the image's data or hidden is not asked of "
    "the hand's points",
    "[fitting]") {
  // The hand's points alone are fitted (the arm is another cluster, or not in view), from the
  // truth, with the camera's view: the forearm's samples are asked to have data.
  const HandModel model;
  const HandPose truth = HandPose::named("palm");
  const Eigen::Isometry3d T = handpose::synth::canonical_view(0.7);
  const handpose::synth::DepthCamera cam = handpose::synth::DepthCamera{}.ideal();
  const handpose::FitView v{cam.fx, cam.fy, cam.cx, cam.cy, cam.width, cam.height};
  const auto fit_hand = [&](const handpose::synth::Scene& scene, bool with_depth) {
    const auto f = cam.render(scene, 1);
    const auto hand = f.indices_of(handpose::synth::Label::hand);
    std::vector<Eigen::Vector3f> hand_points;
    for (const auto i : hand)
      hand_points.push_back(f.points[i]);
    const auto depth = handpose::DepthImage::of(f.points, v);
    REQUIRE(depth.has_value());
    HandFitter fitter(model);
    fitter.set_view(v);
    if (with_depth)
      fitter.set_depth(depth);
    const HandFit fit = fitter.fit(f.points, hand, HandFitStart{truth, T, 1.0});
    REQUIRE(fit.ok());
    return fit;
  };
  const auto hand_only = handpose::synth::hand_primitives(model, truth, false).transformed(T);
  SECTION("the arm in the image, outside the hand's points") {
    const auto scene = handpose::synth::hand_primitives(model, truth, true).transformed(T);
    const HandFit blind = fit_hand(scene, false), seen = fit_hand(scene, true);
    CHECK(blind.residuals.arm_coverage < 0.5);
    CHECK(seen.residuals.arm_coverage > 0.9);
    CHECK(seen.residuals.model_rms < 0.5 * blind.residuals.model_rms);
    CHECK(median_error(seen, model, truth, T) < 0.003);
  }
  SECTION("the arm hidden behind a board in front of it, or in free space") {
    // The board covers the forearm's half from the wrist, 10 cm nearer the camera.
    const Eigen::Vector3d wrist = T * model.joints(truth).wrist;
    const Eigen::Vector3d elbow = T * model.joints(truth).elbow;
    const Eigen::Vector3d centre = wrist + 0.25 * (elbow - wrist) - Eigen::Vector3d(0, 0, 0.1);
    const auto board = handpose::synth::Primitive::box(centre, Eigen::Matrix3d::Identity(),
                                                       Eigen::Vector3d(0.06, 0.06, 0.005),
                                                       handpose::synth::Label::object);
    auto hidden = hand_only;
    hidden.add(board);
    const HandFit free = fit_hand(hand_only, true), behind = fit_hand(hidden, true);
    CHECK(free.residuals.arm_coverage < 0.5);
    CHECK(behind.residuals.model_samples < free.residuals.model_samples);
    CHECK(behind.residuals.model_rms < free.residuals.model_rms);
  }
}

TEST_CASE("HandFitter with a view: a hand's part outside the image is asked to have data",
          "[fitting]") {
  // A crop whose edge cuts the fingers at their middle joints, as a crop too tight for the hand
  // would: the points of the fingers beyond it are not in the crop. The hand's parts outside
  // the image have no data there, so a hand that puts its fingers there pays for them (the
  // forearm, which leaves the image, does not).
  const HandModel model;
  const HandPose truth = HandPose::named("palm");
  const Eigen::Isometry3d T = handpose::synth::canonical_view(0.7);
  const handpose::synth::DepthCamera cam = handpose::synth::DepthCamera{}.ideal();
  const Rendered r = render(model, truth, T);
  const auto k = model.joints(truth).transformed(T).keypoints();
  const auto row = [&](const Eigen::Vector3d& p) { return cam.fy * p.y() / p.z() + cam.cy; };
  // Keypoints 10 and 12: the middle finger's PIP and tip.
  const bool up = row(k[12]) < row(k[0]);
  const int cut = static_cast<int>(std::round(row(k[10])));
  const int top = up ? cut : 0, height = up ? cam.height - cut : cut;
  const handpose::FitView crop{cam.fx, cam.fy, cam.cx, cam.cy - top, cam.width, height};
  std::vector<std::uint32_t> in_crop;
  for (const auto i : r.indices)
    if (crop.sees(r.points[i]))
      in_crop.push_back(i);
  REQUIRE(in_crop.size() < r.indices.size());
  const auto fit_with = [&](const std::vector<std::uint32_t>& indices) {
    handpose::HandFitParams p;
    p.iterations = 1;
    p.damping = 1e7;  // a vanishing step: the truth's own residuals, not a fit's
    HandFitter fitter(model, p);
    fitter.set_view(crop);
    const HandFit fit = fitter.fit(r.points, indices, HandFitStart{truth, T, 1.0});
    REQUIRE(fit.ok());
    return fit;
  };
  const HandFit whole = fit_with(r.indices), cropped = fit_with(in_crop);
  // The same samples either way: the view decides which are asked, not the data.
  CHECK(cropped.residuals.model_samples == whole.residuals.model_samples);
  CHECK(whole.residuals.coverage > 0.9);
  CHECK(cropped.residuals.coverage < whole.residuals.coverage - 0.1);
  CHECK(cropped.residuals.model_rms > 3.0 * whole.residuals.model_rms);
}

TEST_CASE("HandFitter with the frame's depth: a hand's part over the background pays its gap",
          "[fitting]") {
  // A fist's points, and a flat hand laid on them: its fingers reach out over the background,
  // where the frame's depth holds nothing. Without the depth those samples' gaps are measured
  // beyond the subsample's slack (sample_spacings), which a finger laid just off the points
  // hides in; with it they are seen off the silhouette and pay beyond background_spacings.
  const HandModel model;
  const Eigen::Isometry3d T = handpose::synth::canonical_view(0.7);
  const handpose::synth::DepthCamera cam = handpose::synth::DepthCamera{}.ideal();
  const handpose::FitView v{cam.fx, cam.fy, cam.cx, cam.cy, cam.width, cam.height};
  const Rendered r = render(model, HandPose::named("fist"), T);
  const auto depth = handpose::DepthImage::of(r.points, v);
  REQUIRE(depth.has_value());
  const auto residuals = [&](const HandPose& pose, bool with_depth) {
    handpose::HandFitParams p;
    p.iterations = 1;
    p.damping = 1e7;  // a vanishing step: the placement's own residuals, not a fit's
    HandFitter fitter(model, p);
    fitter.set_view(v);
    if (with_depth)
      fitter.set_depth(depth);
    const HandFit fit = fitter.fit(r.points, r.indices, HandFitStart{pose, T, 1.0});
    REQUIRE(fit.ok());
    return fit.residuals;
  };
  const auto flat_blind = residuals(HandPose::named("palm"), false);
  const auto flat_seen = residuals(HandPose::named("palm"), true);
  CHECK(flat_seen.model_samples == flat_blind.model_samples);
  CHECK(flat_seen.model_rms > 1.3 * flat_blind.model_rms);
  CHECK(flat_seen.coverage < flat_blind.coverage);
  // The truth's samples lie on its points: the depth costs them nothing.
  const auto fist_seen = residuals(HandPose::named("fist"), true);
  CHECK(fist_seen.coverage > 0.9);
  CHECK(fist_seen.model_rms < 0.25 * flat_seen.model_rms);
}

TEST_CASE("DepthImage: an organised cloud's depth read in place, and bad images refused",
          "[fitting]") {
  // A 20 x 10 image, depth 1 m + u mm at pixel (u, v), none in row 5.
  const handpose::FitView v{100.0, 100.0, 9.5, 4.5, 20, 10};
  std::vector<Eigen::Vector3f> image;
  for (int r = 0; r < v.height; ++r) {
    for (int u = 0; u < v.width; ++u) {
      const float z = r == 5 ? NAN : 1.0f + 0.001f * static_cast<float>(u);
      image.emplace_back((static_cast<float>(u) - 9.5f) * z / 100.0f,
                         (static_cast<float>(r) - 4.5f) * z / 100.0f, z);
    }
  }
  const auto depth = handpose::DepthImage::of(image, v);
  REQUIRE(depth.has_value());
  CHECK(depth->width() == 20);
  CHECK(depth->height() == 10);
  CHECK(std::abs(depth->at(10, 3) - 1.010) < 1e-6);
  CHECK(std::abs(depth->at(19, 9) - 1.019) < 1e-6);
  CHECK(std::isnan(depth->at(10, 5)));  // no depth there
  CHECK(std::isnan(depth->at(-1, 3)));  // outside the image
  CHECK(std::isnan(depth->at(20, 3)));
  CHECK(std::isnan(depth->at(3, 10)));
  image[3 * 20 + 10] = Eigen::Vector3f(0.0f, 0.0f, 1.5f);  // read in place, not copied
  CHECK(depth->at(10, 3) == 1.5);
  // A cloud that is not the view's image has none; a fitter takes an image only of its view's
  // size, and a view of another size forgets the image.
  CHECK_FALSE(handpose::DepthImage::of(std::vector<Eigen::Vector3f>(199), v).has_value());
  HandFitter fitter;
  CHECK_THROWS_WITH(fitter.set_depth(depth), Catch::Matchers::Contains("view"));
  fitter.set_view(handpose::FitView{100.0, 100.0, 9.5, 4.5, 20, 11});
  CHECK_THROWS_WITH(fitter.set_depth(depth), Catch::Matchers::Contains("view"));
  fitter.set_view(v);
  fitter.set_depth(depth);
  fitter.set_depth(std::nullopt);
  handpose::HandFitParams bad;
  bad.hidden = -0.01;
  CHECK_THROWS_WITH(HandFitter(HandModel{}, bad), Catch::Matchers::Contains("hidden"));
}

TEST_CASE("HandFitter::search finds the hand from the cluster's shape alone", "[fitting]") {
  const HandModel model;
  std::vector<HandPose> poses;
  for (const char* n : {"palm", "fist", "gun"})
    poses.push_back(HandPose::named(n));
  // With a screen that drops most starts after one rigid iteration (the 3 poses give at most
  // 24 starts, which the default screen_keep would keep every one of) and without a screen.
  handpose::HandFitParams screened;
  screened.screen_keep = screened.search_keep;
  handpose::HandFitParams unscreened;
  unscreened.screen_iterations = 0;
  for (const auto& params : {screened, unscreened}) {
    HandFitter fitter(model, params);
    for (const char* name : {"palm", "fist"}) {
      const Rendered r = render(model, HandPose::named(name), view(0.7));
      const HandFit fit = fitter.search(r.points, r.indices, poses);
      REQUIRE(fit.ok());
      INFO(name << ", screen_iterations " << params.screen_iterations << ", screen_keep "
                << params.screen_keep);
      CHECK(median_error(fit, model, HandPose::named(name), view(0.7)) < 0.01);
      CHECK(handpose::gesture_of(handpose::finger_states(model, fit.pose)) == name);
    }
  }
}

TEST_CASE("HandFitter: deterministic, within the limits, statuses and bad parameters",
          "[fitting]") {
  const HandModel model;
  const Rendered r = render(model, HandPose::named("fist"), view(0.7));
  HandFitter fitter(model);
  const HandFitStart start{HandPose::named("palm"), view(0.7), 1.2};
  const HandFit a = fitter.fit(r.points, r.indices, start);
  const HandFit b = HandFitter(model).fit(r.points, r.indices, start);
  REQUIRE(a.ok());
  CHECK(a.pose.angles == b.pose.angles);
  CHECK(a.T_camera_hand.matrix() == b.T_camera_hand.matrix());
  CHECK(a.energy == b.energy);
  CHECK(a.pose.violations().empty());
  CHECK(a.scale >= fitter.params().min_scale);
  CHECK(a.scale <= fitter.params().max_scale);

  const std::vector<std::uint32_t> few(r.indices.begin(), r.indices.begin() + 10);
  CHECK(fitter.fit(r.points, few, start).status == handpose::Status::too_few_points);
  const std::vector<Eigen::Vector3f> holes(500, Eigen::Vector3f::Constant(std::nanf("")));
  CHECK(fitter.fit(holes, {}, start).status == handpose::Status::too_few_points);
  const std::vector<HandPose> poses{HandPose::named("palm")};
  CHECK(fitter.search(holes, {}, poses).status == handpose::Status::too_few_points);

  // A start that is no rigid pose: degenerate, not a throw (it is data, like icp's).
  HandFitStart nan_start = start;
  nan_start.T_camera_hand.translation().x() = std::nan("");
  CHECK(fitter.fit(r.points, r.indices, nan_start).status == handpose::Status::degenerate);
  HandFitStart sheared = start;
  sheared.T_camera_hand.linear()(0, 1) += 0.5;
  CHECK(fitter.fit(r.points, r.indices, sheared).status == handpose::Status::degenerate);
  HandFitStart no_scale = start;
  no_scale.scale = std::numeric_limits<double>::infinity();
  CHECK(fitter.fit(r.points, r.indices, no_scale).status == handpose::Status::degenerate);
  // A fit after a refused start is unchanged by it.
  CHECK(fitter.fit(r.points, r.indices, start).energy == a.energy);
  CHECK_THROWS_WITH(fitter.set_view(handpose::FitView{}), Catch::Matchers::Contains("FitView"));
  CHECK_FALSE(fitter.view().has_value());

  const auto bad = [&](auto&& change, const char* field) {
    handpose::HandFitParams p;
    change(p);
    CHECK_THROWS_WITH(HandFitter(model, p), Catch::Matchers::Contains(field));
  };
  bad([](auto& p) { p.max_points = 0; }, "max_points");
  bad([](auto& p) { p.iterations = 0; }, "iterations");
  bad([](auto& p) { p.huber = std::nan(""); }, "huber");
  bad([](auto& p) { p.outlier = -1.0; }, "outlier");
  bad([](auto& p) { p.model_weight = -1.0; }, "model_weight");
  bad([](auto& p) { p.background_spacings = -1.0; }, "background_spacings");
  bad([](auto& p) { p.min_scale = 1.1; }, "min_scale");
  bad([](auto& p) { p.max_scale = std::numeric_limits<double>::infinity(); }, "max_scale");
  bad([](auto& p) { p.search_keep = 0; }, "search_keep");
  bad([](auto& p) { p.screen_iterations = -1; }, "screen_iterations");
  bad([](auto& p) { p.screen_keep = p.search_keep - 1; }, "screen_keep");
  bad([](auto& p) { p.start_turn = -0.1; }, "start_turn");
  bad([](auto& p) { p.start_turn = std::nan(""); }, "start_turn");
  bad([](auto& p) { p.start_turn = std::numbers::pi / 2; }, "start_turn");
}

TEST_CASE("The search's starts lie along the cluster's long axis and along it turned",
          "[fitting]") {
  // A thin bar of points 12 cm long along x, 0.8 m in front of the camera.
  std::vector<Eigen::Vector3d> bar;
  for (int i = 0; i <= 60; ++i)
    for (int k = 0; k < 3; ++k)
      bar.emplace_back(-0.06 + 0.002 * i, 0.004 * (k - 1), 0.8);
  const HandModel model;
  const std::vector<HandPose> poses{HandPose::named("palm"), HandPose::named("fist")};
  std::vector<handpose::HandFitStart> along, turned;
  handpose::search_starts(bar, model, poses, along);
  const double turn = 30.0 * std::numbers::pi / 180.0;
  handpose::search_starts(bar, model, poses, turned, std::nullopt, turn);
  // One axis, two ends, two facings, two poses; the turns add two axes.
  REQUIRE(along.size() == 8);
  REQUIRE(turned.size() == 3 * along.size());
  const Eigen::Vector3d sight = Eigen::Vector3d::UnitZ();
  int off_axis = 0;
  for (const auto& s : turned) {
    const Eigen::Vector3d y = s.T_camera_hand.linear().col(1);  // towards the fingertips
    const double angle = std::acos(std::min(1.0, std::abs(y.x())));
    CHECK(std::abs(y.dot(sight)) < 1e-9);  // turned about the line of sight only
    CHECK((angle < 1e-6 || std::abs(angle - turn) < 1e-6));
    off_axis += angle > 1e-6 ? 1 : 0;
    CHECK((s.T_camera_hand.linear().transpose() * s.T_camera_hand.linear()).isIdentity(1e-12));
  }
  CHECK(off_axis == 2 * static_cast<int>(along.size()));
}

TEST_CASE("Finger states: the thumb is out only clear of the palm and the fingers", "[fitting]") {
  const HandModel model;
  const auto& d = model.dimensions();
  const auto j = model.joints(HandPose{});  // the flat hand, fingers along +y
  // 10 mm over the palm's face: the palm is nearest.
  CHECK(handpose::detail::gap_to_hand(model, j, Eigen::Vector3d(0.0, 0.0, 0.015 + 0.010)) ==
        Approx(0.010).margin(1e-9));
  // 5 mm beside the index's proximal bone, on the thumb's side: the finger's surface is nearest.
  const Eigen::Vector3d mid = 0.5 * (j.fingers[0][0] + j.fingers[0][1]);
  const Eigen::Vector3d along = (j.fingers[0][1] - j.fingers[0][0]).normalized();
  const Eigen::Vector3d side = along.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d beside = mid + side * (d.finger_radius[0] + 0.005);
  CHECK(beside.x() > mid.x());
  CHECK(handpose::detail::gap_to_hand(model, j, beside) == Approx(0.005).margin(1e-9));
  // The gun's thumb is out; asked to clear the hand by more than it does, it is across.
  const HandPose gun = HandPose::named("gun");
  CHECK(handpose::finger_states(model, gun).thumb == handpose::ThumbState::out);
  handpose::FingerStateParams far;
  far.clear_radii = 20.0;
  CHECK(handpose::finger_states(model, gun, far).thumb == handpose::ThumbState::across);
}

TEST_CASE("Gestures from finger states: every named gesture reads as itself", "[fitting]") {
  for (const Handedness hand : {Handedness::right, Handedness::left}) {
    const HandModel model({}, handpose::JointLimits::standard(), hand);
    for (const char* name : {"palm", "fist", "gun", "pointing", "victory", "thumbs_up", "ok",
                             "pinch", "count_3", "count_4"}) {
      INFO(name);
      CHECK(handpose::gesture_of(handpose::finger_states(model, HandPose::named(name))) == name);
    }
    // Half-bent fingers are no named gesture.
    CHECK(handpose::gesture_of(handpose::finger_states(model, HandPose::named("approach_2"))) ==
          "other");
    // Only the names asked for: four fingers with the thumb across are a palm without count_4,
    // and a pointing hand is no gun.
    const std::vector<std::string> paper{"palm", "fist", "gun"};
    CHECK(handpose::gesture_of(handpose::finger_states(model, HandPose::named("count_4")), paper) ==
          "palm");
    CHECK(handpose::gesture_of(handpose::finger_states(model, HandPose::named("pointing")),
                               paper) == "other");
  }
  // The thumb's states scale with the hand.
  handpose::HandDimensions small;
  small.scale = 0.8;
  const HandModel model(small);
  CHECK(handpose::finger_states(model, HandPose::named("gun")).thumb == handpose::ThumbState::out);
  CHECK(handpose::finger_states(model, HandPose::named("ok")).thumb ==
        handpose::ThumbState::touching);
  CHECK(handpose::finger_states(model, HandPose::named("ok")).touched == 0);
}

TEST_CASE("HandFitter reads ten gestures on synthetic Kinect frames", "[fitting][slow]") {
  // Each gesture at three turns of the hand, with the full sensor model; the search knows the
  // ten poses but not which, nor where the hand is. Numbers: benchmarks/README.md.
  const std::vector<std::string> names{"palm",      "fist", "gun",   "pointing", "victory",
                                       "thumbs_up", "ok",   "pinch", "count_3",  "count_4"};
  std::vector<HandPose> poses;
  for (const auto& n : names)
    poses.push_back(HandPose::named(n));
  const HandModel model;
  const handpose::synth::DepthCamera cam;
  HandFitter fitter(model);
  for (const auto& [distance, floor] : {std::pair{1.8, 26}, std::pair{1.2, 24}}) {
    int right = 0;
    std::vector<double> errors;
    for (int turn = 0; turn < 3; ++turn) {
      for (const auto& truth : names) {
        Eigen::Isometry3d T = handpose::synth::canonical_view(distance);
        T.rotate(Eigen::AngleAxisd(0.25 * (turn - 1), Eigen::Vector3d(0.3, 1.0, 0.2).normalized()));
        const auto f = cam.render(
            handpose::synth::hand_primitives(model, HandPose::named(truth), true).transformed(T),
            static_cast<std::uint64_t>(1 + turn));
        auto idx = f.indices_of(handpose::synth::Label::hand);
        const auto arm = f.indices_of(handpose::synth::Label::arm);
        idx.insert(idx.end(), arm.begin(), arm.end());
        const HandFit fit = fitter.search(f.points, idx, poses);
        REQUIRE(fit.ok());
        CHECK(fit.pose.violations().empty());
        right += handpose::gesture_of(handpose::finger_states(model, fit.pose)) == truth ? 1 : 0;
        errors.push_back(median_error(fit, model, HandPose::named(truth), T));
      }
    }
    std::nth_element(errors.begin(), errors.begin() + 15, errors.end());
    std::printf("HandFitter at %.1f m: %d of 30 gestures right, median keypoint error %.1f mm\n",
                distance, right, errors[15] * 1e3);
    INFO("at " << distance << " m");
    CHECK(right >= floor);
  }
}

TEST_CASE("hand_reach: every keypoint of every named pose lies within it", "[fitting]") {
  for (const double size : {0.85, 1.0, 1.15}) {
    handpose::HandDimensions dims;
    dims.scale = size;
    const HandModel model(dims);
    const double reach = handpose::hand_reach(model, 1.25);
    for (const auto& name : HandPose::names()) {
      for (const auto& k : model.joints(HandPose::named(name)).keypoints())
        CHECK(k.norm() * 1.25 < reach);
    }
    CHECK(reach < 1.25 * 0.25 * size);  // no farther than a hand's length
    CHECK(handpose::hand_reach(model, 1.0) == Approx(reach / 1.25));
  }
}
