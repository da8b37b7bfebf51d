// SPDX-License-Identifier: BSD-3-Clause
// The fitted hand inside matching (HandFitStage): on the hand track, frame after frame.
#include <algorithm>
#include <numbers>
#include <optional>
#include <cmath>
#include <string>
#include <vector>

#include <handpose/matching.hpp>
#include <handpose/synth.hpp>
#include <support/catch.hpp>
#include <support/matching.hpp>

using namespace handpose;
namespace hs = handpose::synth;
using handpose::test::gesture_params;

namespace {

TemplateSet paper_set() {
  static const TemplateSet all = hs::make_templates();
  TemplateSet s;
  for (const char* n : {"palm", "gun", "fist"})
    s.add(all.at(n));
  return s;
}

// The mean distance [m] of the fit's 21 keypoints from the truth's.
double keypoint_error(const FittedHand& h, const HandJoints& truth) {
  const auto want = truth.keypoints();
  double sum = 0.0;
  for (std::size_t k = 0; k < want.size(); ++k)
    sum += (h.fit.keypoints[k] - want[k]).norm();
  return sum / static_cast<double>(want.size());
}

// Frames of a hand of `model` in `pose` before a wall at 1.8 m, drifting 2 mm a frame, with
// their truth.
struct Frames {
  std::vector<std::vector<Eigen::Vector3f>> clouds;
  std::vector<HandJoints> truth;
};
Frames drifting_hand(const HandModel& model, const char* pose, int n) {
  Frames out;
  for (int i = 0; i < n; ++i) {
    hs::SceneSpec spec;
    spec.pose = HandPose::named(pose);
    spec.T_camera_hand = Eigen::Translation3d(0.002 * i, 0.0, 1.8) *
                         Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX());
    spec.T_camera_hand = spec.T_camera_hand * Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY());
    out.clouds.push_back(hs::DepthCamera{}
                             .render(hs::make_scene(spec, model), static_cast<std::uint64_t>(i + 1))
                             .points);
    out.truth.push_back(model.joints(spec.pose).transformed(spec.T_camera_hand));
  }
  return out;
}

}  // namespace

TEST_CASE("the hand track carries its fitted hand: keypoints, the gesture as its label",
          "[matching][fit]") {
  HandPoseEstimator est(paper_set(), gesture_params());
  const auto seq = hs::make_sequence("static", {.seed = 4});
  for (const int i : {0, 1, 2, 3, 60, 61, 62, 63, 64, 120, 121, 122, 123, 124}) {
    const auto& r = est.process(seq.render(static_cast<std::size_t>(i)).points);
    const auto& truth = seq.frames[static_cast<std::size_t>(i)].truth;
    const Track* h = r.track("hand");
    REQUIRE(h != nullptr);
    REQUIRE(h->hand.has_value());
    CHECK(h->hand->fit.ok());
    CHECK(h->template_name == h->hand->gesture);  // LabelSource::fitted, the default
    CHECK(std::any_of(h->candidates.begin(), h->candidates.end(),
                      [&](const Candidate& c) { return c.template_name == h->matched_template; }));
    CHECK(h->hand->fit.handedness == Handedness::right);
    CHECK(std::abs(h->hand->fit.scale - 1.0) < 0.05);
    CHECK(keypoint_error(*h->hand, truth.joints) < 0.012);
    // Within the frames of hysteresis after each change (60 and 120), the truth.
    if (i != 60 && i != 120)
      CHECK(h->hand->gesture == truth.gesture);
  }
}

TEST_CASE("a tracked fitted hand registers its own template and its gesture's, not them all",
          "[matching][fit]") {
  static const TemplateSet all = hs::make_templates();
  TemplateSet named;  // the ten gestures finger states name
  for (const auto& t : all.templates) {
    if (t.kind == TemplateKind::gesture && has_gesture_rule(t.name))
      named.add(t);
  }
  REQUIRE(named.size() == 10);
  auto p = gesture_params();
  HandPoseEstimator by_fit(named, p);
  p.matcher.fit.templates_by_fit = false;
  HandPoseEstimator every(named, p);
  const auto seq = hs::make_sequence("static", {.seed = 1});
  const auto run = [](const Track& t) {
    return std::count_if(t.candidates.begin(), t.candidates.end(),
                         [](const Candidate& c) { return std::isfinite(c.score); });
  };
  int tracked = 0;
  for (std::size_t i = 0; i < 12; ++i) {
    const auto cloud = seq.render(i).points;
    const FrameResult& ra = by_fit.process(cloud);
    const Track* a = ra.track("hand");
    const Track* b = every.process(cloud).track("hand");
    REQUIRE(a != nullptr);
    REQUIRE(b != nullptr);
    REQUIRE(a->hand.has_value());
    CHECK(a->candidates.size() == 10);  // the others stand at the pose, not run
    CHECK(a->template_name == "palm");
    CHECK(b->template_name == "palm");
    // After the first search's confirmations (full searches of every template).
    const auto confirmed = static_cast<std::size_t>(1 + p.matcher.follow.confirm_searches);
    if (ra.state == TrackState::tracking && i >= confirmed) {
      ++tracked;
      CHECK(run(*a) >= 1);
      CHECK(run(*a) <= 2);
      CHECK(run(*b) == 10);
      const auto best = std::min_element(
          a->candidates.begin(), a->candidates.end(),
          [](const Candidate& x, const Candidate& y) { return x.score < y.score; });
      CHECK(best->template_name == a->matched_template);
    }
  }
  CHECK(tracked >= 8);
}

TEST_CASE("a tracked hand named by its templates registers a subset of them, and follows a change",
          "[matching][fit][slow]") {
  // The 15 gestures: the approach poses have no finger-state rule, so the templates name the
  // track. `static` changes its gesture at frame 60.
  static const TemplateSet all = hs::make_templates();
  TemplateSet gestures;
  for (const auto& t : all.templates) {
    if (t.kind == TemplateKind::gesture)
      gestures.add(t);
  }
  REQUIRE(gestures.size() == 15);
  const auto p = gesture_params();
  HandPoseEstimator est(gestures, p);
  const auto seq = hs::make_sequence("static", {.seed = 1});
  int tracked = 0, subset = 0, right = 0, frames = 0, moved = 0;
  int palm_frames = 0, sibling = 0;          // approach_1 reads as a palm too: the palm's sibling
  std::optional<FingerStates> before, last;  // the fitted fingers two frames and one frame back
  for (std::size_t i = 0; i < 75; ++i) {
    const FrameResult& r = est.process(seq.render(i).points, seq.frames[i].time);
    const Track* h = r.track("hand");
    REQUIRE(h != nullptr);
    CHECK(h->candidates.size() == 15);
    ++frames;
    right += h->template_name == seq.frames[i].truth.gesture ? 1 : 0;
    const bool fingers_moved = before && last && !(*before == *last);
    before = last;
    last = h->hand ? std::optional(h->hand->fingers) : std::nullopt;
    if (r.state != TrackState::tracking)
      continue;
    ++tracked;
    const auto run = std::count_if(h->candidates.begin(), h->candidates.end(),
                                   [](const Candidate& c) { return std::isfinite(c.score); });
    subset += run < 15 ? 1 : 0;
    if (i < 60) {
      ++palm_frames;
      sibling += std::count_if(h->candidates.begin(), h->candidates.end(), [](const Candidate& c) {
        return c.template_name == "approach_1" && std::isfinite(c.score);
      });
    }
    if (fingers_moved) {  // the carried fit's fingers changed: every template, once
      ++moved;
      CHECK(run == 15);
    }
  }
  CHECK(tracked >= 65);
  CHECK(moved >= 1);  // the gesture change at frame 60
  // Every template only where the fingers moved or the subset fits worse.
  CHECK(subset >= tracked * 8 / 10);
  CHECK(right >= frames - 4);  // the change's hysteresis
  // The sibling is probed every other frame, not on every one, nor once in 15.
  CHECK(sibling >= palm_frames * 4 / 10);
  CHECK(sibling < palm_frames);
}

TEST_CASE("a smaller left hand: its handedness found, its scale settling and changing slowly",
          "[matching][fit]") {
  HandDimensions dims;
  dims.scale = 0.88;
  const HandModel left(dims, JointLimits::standard(), Handedness::left);
  // A gun: a flat palm's mirror image is nearly the other hand turned over.
  const Frames f = drifting_hand(left, "gun", 12);
  HandPoseEstimator est(paper_set(), gesture_params());
  double last_scale = 0.0;
  int left_frames = 0;
  for (std::size_t i = 0; i < f.clouds.size(); ++i) {
    const Track* h = est.process(f.clouds[i]).track("hand");
    REQUIRE(h != nullptr);
    REQUIRE(h->hand.has_value());
    left_frames += h->hand->fit.handedness == Handedness::left ? 1 : 0;
    CHECK(h->template_name == "gun");
    // From the second frame the track registers the mirrored templates (the fit found a left
    // hand): the template's pose is the hand's, not the right-handed one turned half round.
    const Eigen::Isometry3d T_truth =
        Eigen::Translation3d(0.002 * static_cast<double>(i), 0.0, 1.8) *
        Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()) *
        Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY());
    if (i > 0) {
      CHECK(h->matched_template == "gun");
      CHECK(Eigen::AngleAxisd(T_truth.linear().transpose() * h->T_camera_model.linear()).angle() <
            0.2);
    }
    CHECK(keypoint_error(*h->hand, f.truth[i]) < 0.012);
    const double s = h->hand->fit.scale;
    CHECK(std::abs(s - 0.88) < 0.06);
    if (i > 0)
      CHECK(std::abs(s - last_scale) < 0.02);
    last_scale = s;
  }
  CHECK(left_frames == static_cast<int>(f.clouds.size()));
}

TEST_CASE("a new track's hand is the one of the lower energy over its first frames",
          "[matching][fit]") {
  // Doubled noise (gestures, seed 3): the first frame's search fits a left hand to a right
  // one, by a small margin of energy. The next side_frames frames search the other hand too.
  const auto seq = hs::make_sequence("gestures", {.seed = 3, .noise_scale = 2.0});
  EstimatorParams p = gesture_params();
  p.matcher.seed = 3;
  const auto hands = [&](int side_frames) {
    p.matcher.fit.side_frames = side_frames;
    HandPoseEstimator est(paper_set(), p);
    std::vector<Handedness> out;
    for (std::size_t i = 0; i < 10; ++i) {
      const Track* h = est.process(seq.render(i).points, seq.frames[i].time).track("hand");
      REQUIRE(h != nullptr);
      REQUIRE(h->hand.has_value());
      out.push_back(h->hand->fit.handedness);
    }
    return out;
  };
  const auto alone = hands(0);  // the first search decides, and the track keeps its hand
  CHECK(std::count(alone.begin(), alone.end(), Handedness::left) == 10);
  const auto summed = hands(2);
  CHECK(summed.front() == Handedness::left);
  CHECK(std::count(summed.begin() + 1, summed.end(), Handedness::right) == 9);
}

TEST_CASE("which label a track reports: the fitted gesture, the template's, or no fit",
          "[matching][fit]") {
  const auto seq = hs::make_sequence("static", {.seed = 4});
  const auto frame = seq.render(62).points;  // a gun
  EstimatorParams p = gesture_params();
  p.matcher.fit.label = LabelSource::template_;
  {
    HandPoseEstimator est(paper_set(), p);
    const Track* h = est.process(frame).track("hand");
    REQUIRE(h != nullptr);
    CHECK(h->template_name == h->matched_template);
    REQUIRE(h->hand.has_value());
    CHECK(h->hand->gesture == "gun");
  }
  p.matcher.fit.enabled = false;
  {
    HandPoseEstimator est(paper_set(), p);
    const Track* h = est.process(frame).track("hand");
    REQUIRE(h != nullptr);
    CHECK(!h->hand.has_value());
    CHECK(h->template_name == h->matched_template);
  }
  // A set with a pose finger states cannot name (approach_1 reads as a palm) keeps the
  // templates' names, and the fitted reading beside them.
  static const TemplateSet all = hs::make_templates();
  TemplateSet with_approach = paper_set();
  with_approach.add(all.at("approach_1"));
  HandPoseEstimator est(with_approach, gesture_params());
  const Track* h = est.process(frame).track("hand");
  REQUIRE(h != nullptr);
  CHECK(h->template_name == h->matched_template);
  REQUIRE(h->hand.has_value());
  CHECK(h->hand->gesture == "gun");
}

TEST_CASE("hands of other sizes and proportions: the fit takes their scale and keypoints",
          "[matching][fit][slow]") {
  // Three hands of the population (synth::population_hand), none of them the templates' hand,
  // through static's first 70 frames: its first gesture and the change to the second at 60.
  for (std::size_t k = 0; k < 3; ++k) {
    const HandDimensions dims = hs::population_hand(11, k);
    INFO("hand " << k << ", scale " << dims.scale);
    HandPoseEstimator est(paper_set(), gesture_params());
    const auto seq = hs::make_sequence("static", {.seed = 5, .hand = dims});
    for (std::size_t i = 0; i < 70; ++i) {
      INFO("frame " << i);
      const auto& truth = seq.frames[i].truth;
      const Track* h = est.process(seq.render(i).points, seq.frames[i].time).track("hand");
      REQUIRE(h != nullptr);
      REQUIRE(h->hand.has_value());
      if (i == 60 || i == 61)
        continue;  // the hysteresis of the change
      CHECK(h->hand->gesture == truth.gesture);
      CHECK(keypoint_error(*h->hand, truth.joints) < 0.015);
    }
  }
}

TEST_CASE("the fit's parameters are validated with the matcher's, naming the field",
          "[matching][fit]") {
  const auto bad = [](auto&& change) {
    EstimatorParams p;
    change(p.matcher.fit);
    return HandPoseEstimator(paper_set(), p);
  };
  CHECK_THROWS_WITH(bad([](FitStageParams& f) { f.refit_ratio = 0.5; }),
                    Contains("FitStageParams: refit_ratio"));
  CHECK_THROWS_WITH(bad([](FitStageParams& f) { f.level_rate = 0.0; }),
                    Contains("FitStageParams: level_rate"));
  CHECK_THROWS_WITH(bad([](FitStageParams& f) { f.label_frames = 0; }),
                    Contains("FitStageParams: label_frames"));
  CHECK_THROWS_WITH(bad([](FitStageParams& f) { f.min_inlier_share = 1.5; }),
                    Contains("FitStageParams: min_inlier_share"));
  CHECK_THROWS_WITH(bad([](FitStageParams& f) { f.min_inlier_share = std::nan(""); }),
                    Contains("FitStageParams: min_inlier_share"));
  CHECK_THROWS_WITH(bad([](FitStageParams& f) { f.template_angle = 0.0; }),
                    Contains("FitStageParams: template_angle"));
  CHECK_THROWS_WITH(bad([](FitStageParams& f) { f.template_distance = std::nan(""); }),
                    Contains("FitStageParams: template_angle and template_distance"));
  CHECK_THROWS_WITH(bad([](FitStageParams& f) { f.retry_frames = -1; }),
                    Contains("FitStageParams: retry_frames"));
  CHECK_THROWS_WITH(bad([](FitStageParams& f) { f.side_frames = -1; }),
                    Contains("FitStageParams: retry_frames and side_frames"));
  CHECK_THROWS_WITH(bad([](FitStageParams& f) { f.fit.huber = -1.0; }),
                    Contains("HandFitParams: huber"));
  CHECK_THROWS_WITH(bad([](FitStageParams& f) { f.view = FitView{}; }), Contains("FitView"));
}

TEST_CASE("the fitted hand is the same for every thread count", "[matching][fit][threads]") {
  const auto seq = hs::make_sequence("static", {.seed = 9, .frames = 4});
  const auto run = [&](int threads) {
    EstimatorParams p = gesture_params();
    p.matcher.num_threads = threads;
    HandPoseEstimator est(paper_set(), p);
    std::vector<FittedHand> out;
    for (std::size_t i = 0; i < seq.size(); ++i) {
      const Track* h = est.process(seq.render(i).points).track("hand");
      REQUIRE(h != nullptr);
      REQUIRE(h->hand.has_value());
      out.push_back(*h->hand);
    }
    return out;
  };
  const auto a = run(1), b = run(2);
  for (std::size_t i = 0; i < a.size(); ++i) {
    CHECK(a[i].gesture == b[i].gesture);
    CHECK(a[i].fit.energy == b[i].fit.energy);
    CHECK(a[i].fit.pose.angles == b[i].fit.pose.angles);
    CHECK(a[i].fit.keypoints == b[i].fit.keypoints);
  }
}
