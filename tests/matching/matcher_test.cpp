// SPDX-License-Identifier: BSD-3-Clause
#include <algorithm>
#include <cmath>
#include <limits>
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

// Noise-free templates rendered once for the file.
const TemplateSet& all_templates() {
  static const TemplateSet t = hs::make_templates();
  return t;
}

TemplateSet only(const std::vector<std::string>& names) {
  TemplateSet s;
  for (const auto& n : names)
    s.add(all_templates().at(n));
  return s;
}

// A frame of the hand in `pose` at T (wall behind), rendered with the Kinect model.
std::vector<Eigen::Vector3f> frame_of(const char* pose, const Eigen::Isometry3d& T,
                                      bool hand = true, std::uint64_t seed = 1) {
  hs::SceneSpec spec;
  spec.pose = hs::HandPose::named(pose);
  spec.T_camera_hand = T;
  spec.hand = hand;
  return hs::DepthCamera{}.render(hs::make_scene(spec), seed).points;
}

double translation_error(const Track& t, const Eigen::Isometry3d& truth) {
  return (t.T_camera_model.translation() - truth.translation()).norm();
}

}  // namespace

TEST_CASE("Algorithm 2: search on the first frame, then tracking; the label follows the gesture",
          "[matching]") {
  HandPoseEstimator est(only({"palm", "gun", "fist"}), gesture_params());
  const auto seq = hs::make_sequence("static", {.seed = 4});
  std::vector<std::string> labels;
  for (const int i : {0, 1, 2, 3, 60, 61, 62, 63, 64, 120, 121, 122, 123, 124}) {
    const auto& r = est.process(seq.render(static_cast<std::size_t>(i)).points);
    const Track* h = r.track("hand");
    REQUIRE(h != nullptr);
    CHECK(r.state == (i == 0 ? TrackState::searching : TrackState::tracking));
    CHECK(h->candidates.size() == 3);
    double sum = 0.0;
    for (const auto& c : h->candidates)
      sum += c.probability;
    CHECK(sum == Approx(1.0));
    labels.push_back(h->template_name);
    CHECK(translation_error(*h, seq.frames[static_cast<std::size_t>(i)].truth.T_camera_hand) <
          0.02);
    CHECK(r.timings_ms.total >= r.timings_ms.matching);
  }
  // Right from the start, and within the two frames of hysteresis after each change.
  for (const std::size_t k : {0u, 1u, 2u, 3u})
    CHECK(labels[k] == "palm");
  for (const std::size_t k : {6u, 7u, 8u})
    CHECK(labels[k] == "gun");
  for (const std::size_t k : {11u, 12u, 13u})
    CHECK(labels[k] == "fist");
}

TEST_CASE("the tracking module: loss when the hand leaves, recovery when it returns or jumps",
          "[matching]") {
  HandPoseEstimator est(only({"palm", "gun", "fist"}), gesture_params());
  const Eigen::Isometry3d T = hs::canonical_view(1.8);
  REQUIRE(est.process(frame_of("palm", T)).state == TrackState::searching);
  REQUIRE(est.process(frame_of("palm", T)).state == TrackState::tracking);
  // The hand leaves: the track coasts (lost) for a few frames, then nothing is tracked.
  const auto away = frame_of("palm", T, false);
  CHECK(est.process(away).state == TrackState::lost);
  CHECK(est.process(away).state == TrackState::lost);
  CHECK(est.process(away).state == TrackState::lost);
  const auto& gone = est.process(away);
  CHECK(gone.state == TrackState::empty);
  CHECK(gone.tracks.empty());
  // It comes back elsewhere: a fresh search finds it.
  Eigen::Isometry3d back = T;
  back.translation() += Eigen::Vector3d(0.15, -0.05, 0.0);
  const auto& again = est.process(frame_of("fist", back));
  CHECK(again.state == TrackState::searching);
  REQUIRE(again.track("hand") != nullptr);
  CHECK(again.track("hand")->template_name == "fist");
  CHECK(translation_error(*again.track("hand"), back) < 0.02);
  // A sudden jump of 25 cm between two frames (no hand moves that fast): not tracked through;
  // the track is re-initialised on the hand where it now is.
  Eigen::Isometry3d jump = back;
  jump.translation() += Eigen::Vector3d(-0.25, 0.0, 0.0);
  const auto& j = est.process(frame_of("fist", jump));
  CHECK(j.state == TrackState::searching);
  REQUIRE(j.track("hand") != nullptr);
  CHECK(translation_error(*j.track("hand"), jump) < 0.02);
  // reset() forgets the track.
  est.reset();
  CHECK(est.process(frame_of("fist", jump)).state == TrackState::searching);
}

TEST_CASE("matching is deterministic for a seed and every thread count", "[matching][threads]") {
  const auto seq = hs::make_sequence("static", {.seed = 9, .frames = 4});
  std::vector<std::vector<Eigen::Vector3f>> frames;
  for (std::size_t i = 0; i < seq.size(); ++i)
    frames.push_back(seq.render(i).points);
  const auto run = [&](int threads) {
    EstimatorParams p = gesture_params();
    p.matcher.num_threads = threads;
    HandPoseEstimator est(only({"palm", "gun", "fist"}), p);
    std::vector<FrameResult> out;
    for (const auto& f : frames)
      out.push_back(est.process(f));
    return out;
  };
  const auto a = run(1), b = run(2), c = run(1);
  for (std::size_t i = 0; i < a.size(); ++i) {
    REQUIRE(a[i].tracks.size() == 1);
    for (const auto* other : {&b[i], &c[i]}) {
      REQUIRE(other->tracks.size() == 1);
      CHECK(other->tracks[0].template_name == a[i].tracks[0].template_name);
      CHECK(other->tracks[0].T_camera_model.matrix() == a[i].tracks[0].T_camera_model.matrix());
      CHECK(other->tracks[0].rmse == a[i].tracks[0].rmse);
    }
  }
}

TEST_CASE("Algorithm 3: the object named on the first frame, then the interaction", "[matching]") {
  EstimatorParams p;
  p.matcher.mode = MatchMode::grasping;
  p.matcher.seed = 2;
  HandPoseEstimator est(all_templates(), p);
  CHECK(est.matcher().grasping());
  const auto seq = hs::make_sequence("ball", {.seed = 2, .speed = 3.0});
  int touching = 0, interaction = 0;
  for (std::size_t i = 0; i < seq.size(); ++i) {
    const auto& r = est.process(seq.render(i).points);
    const auto& truth = seq.frames[i].truth;
    if (i == 0) {
      CHECK(r.state == TrackState::searching);
      REQUIRE(r.track("object") != nullptr);
      CHECK(r.track("object")->template_name == "ball");
      CHECK(translation_error(*r.track("object"), truth.T_camera_object) < 0.01);
      REQUIRE(r.track("hand") != nullptr);
      CHECK(r.track("hand")->template_name == "approach_1");
    }
    if (truth.touching) {
      ++touching;
      if (r.state == TrackState::interaction) {
        ++interaction;
        REQUIRE(r.track("hand") != nullptr);
        CHECK(r.track("hand")->template_name == "hand_ball");
        REQUIRE(r.track("object") != nullptr);
        CHECK(r.track("object")->template_name == "ball");
      }
    } else if (r.state != TrackState::interaction) {
      CHECK(r.tracks.size() == 2);  // hand and object apart
    }
  }
  CHECK(touching > 10);
  CHECK(interaction >= touching * 9 / 10);
}

TEST_CASE("the object is named by a fit of its whole cluster (a forearm's end is no ball)",
          "[matching]") {
  // At 2.5 m the end of the forearm is a cluster of its own, and the ball fits it better than
  // the bottle fits the bottle, and the bottle it better than the ball fits the ball, as long
  // as only the points inside the template's box and the template's matched points count.
  for (const char* object : {"ball", "bottle"}) {
    CAPTURE(object);
    const auto seq = hs::make_sequence(object, {.seed = 1, .hand_distance = 2.5, .frames = 1});
    EstimatorParams p;
    p.matcher.mode = MatchMode::grasping;
    p.matcher.seed = 1;
    HandPoseEstimator est(all_templates(), p);
    const auto& r = est.process(seq.render(0).points);
    REQUIRE(r.track("object") != nullptr);
    CHECK(r.track("object")->template_name == object);
    CHECK(translation_error(*r.track("object"), seq.frames[0].truth.T_camera_object) < 0.015);
  }
}

TEST_CASE("bad input: empty, all-NaN and cluster-free frames; odd template sets", "[matching]") {
  HandPoseEstimator est(only({"palm", "fist"}), gesture_params());
  const std::vector<Eigen::Vector3f> empty;
  CHECK(est.process(empty).state == TrackState::empty);
  CHECK(est.process(empty).tracks.empty());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<Eigen::Vector3f> holes(640 * 480, Eigen::Vector3f(nan, nan, nan));
  CHECK(est.process(holes).state == TrackState::empty);
  // A wall and nothing else: the plane is removed, no cluster remains.
  const auto wall = frame_of("palm", hs::canonical_view(1.8), false);
  const auto& w = est.process(wall);
  CHECK(w.state == TrackState::empty);
  CHECK(w.cluster_count == 0);
  // Then a hand: found as usual.
  CHECK(est.process(frame_of("fist", hs::canonical_view(1.8))).track("hand")->template_name ==
        "fist");
  // One template: it is the answer, with probability 1.
  HandPoseEstimator one(only({"palm"}), gesture_params());
  const auto& r = one.process(frame_of("palm", hs::canonical_view(1.8)));
  REQUIRE(r.track("hand") != nullptr);
  CHECK(r.track("hand")->candidates.size() == 1);
  CHECK(r.track("hand")->candidates[0].probability == Approx(1.0));
  // Sets that cannot work are refused when the estimator is made.
  CHECK_THROWS_WITH(HandPoseEstimator(TemplateSet{}), Contains("empty"));
  CHECK_THROWS_WITH(HandPoseEstimator(only({"ball"})), Contains("gesture"));
  EstimatorParams named = gesture_params();
  named.matcher.gestures = {"palm", "wave"};
  CHECK_THROWS_WITH(HandPoseEstimator(only({"palm"}), named), Contains("wave"));
  // A name the set has, but not as a gesture: an object cannot be a hand's pose.
  named.matcher.gestures = {"palm", "ball"};
  CHECK_THROWS_WITH(HandPoseEstimator(only({"palm", "ball"}), named),
                    Contains("MatcherParams: \"ball\" is an object template, not a gesture one"));
  EstimatorParams bad = gesture_params();
  bad.matcher.loss.score = 0.0;
  CHECK_THROWS_WITH(HandPoseEstimator(only({"palm"}), bad), Contains("LossParams: score"));
  bad = gesture_params();
  bad.clusters.eps = -1.0;
  CHECK_THROWS_WITH(HandPoseEstimator(only({"palm"}), bad), Contains("eps"));
}

TEST_CASE("a left hand's templates: rendered of a left hand, or refused unless the set's",
          "[matching]") {
  const std::vector<std::string> names{"palm", "approach_1", "fist"};
  hs::TemplateParams lp;
  lp.handedness = Handedness::left;
  const TemplateSet left_all = hs::make_templates(lp);
  const auto from = [](const TemplateSet& all, const std::vector<std::string>& ns) {
    TemplateSet s;
    for (const auto& n : ns)
      s.add(all.at(n));
    return s;
  };
  // A left hand reaching, seen from the grasp view (its back turned towards the camera).
  hs::SceneSpec spec;
  spec.pose = hs::HandPose::named("approach_1");
  spec.T_camera_hand = hs::template_view("approach_1", 1.8);
  const HandModel left_hand({}, JointLimits::standard(), Handedness::left);
  const auto frame = hs::DepthCamera{}.render(hs::make_scene(spec, left_hand), 1).points;
  // The hand track's score once the fit has found the left hand (its templates from frame 1).
  const auto score = [&](HandPoseEstimator& est) {
    const Track* hand = nullptr;
    for (int i = 0; i < 3; ++i)
      hand = est.process(frame).track("hand");
    REQUIRE(hand != nullptr);
    REQUIRE(hand->hand);
    CHECK(hand->hand->fit.handedness == Handedness::left);
    return hand->score;
  };
  // Seen so, a left hand's back is nearly a right hand's palm: the fit is told the hand.
  EstimatorParams ep = gesture_params();
  ep.matcher.fit.hands = FitHands::left;
  HandPoseEstimator mirrored(only(names), ep);
  HandPoseEstimator rendered(only(names), ep);
  rendered.set_left_templates(from(left_all, names));
  const double with_mirrored = score(mirrored);
  const double with_rendered = score(rendered);
  INFO("score mirrored " << with_mirrored << " rendered " << with_rendered);
  CHECK(with_rendered < 0.7 * with_mirrored);
  // Another set is refused, and the templates in use are kept: the same tracks as before.
  HandPoseEstimator kept(only(names), ep);
  kept.set_left_templates(from(left_all, names));
  CHECK_THROWS_WITH(kept.set_left_templates(from(left_all, {"palm", "approach_1"})),
                    Contains("2 templates, the set has 3"));
  CHECK_THROWS_WITH(kept.set_left_templates(from(left_all, {"palm", "fist", "approach_1"})),
                    Contains("template 1 is \"fist\", the set's \"approach_1\""));
  CHECK(score(kept) == with_rendered);
}

TEST_CASE("a new search starts on the nearest large cluster, or on the largest when told",
          "[matching]") {
  // A hand at 0.9 m with no wall, and behind it a larger thing (a 35 cm square of points at
  // 1.3 m: too narrow to be taken for a background plane, small enough to be a cluster).
  hs::SceneSpec spec;
  spec.wall_distance = 0.0;
  spec.T_camera_hand = hs::canonical_view(0.9);
  std::vector<Eigen::Vector3f> frame = hs::DepthCamera{}.render(hs::make_scene(spec), 1).points;
  const std::size_t hand_points = static_cast<std::size_t>(std::count_if(
      frame.begin(), frame.end(), [](const Eigen::Vector3f& q) { return q.allFinite(); }));
  for (int i = 0; i < 120; ++i) {
    for (int j = 0; j < 120; ++j)
      frame.emplace_back(-0.175f + 0.003f * static_cast<float>(i),
                         -0.175f + 0.003f * static_cast<float>(j), 1.3f);
  }
  REQUIRE(120u * 120u > hand_points);  // the square is the larger cluster
  EstimatorParams p = gesture_params();
  HandPoseEstimator nearest(only({"palm", "fist"}), p);
  const Track* h = nearest.process(frame).track("hand");
  REQUIRE(h != nullptr);
  CHECK(translation_error(*h, spec.T_camera_hand) < 0.02);
  CHECK(h->matched_template == "palm");

  // On the largest, the square: the templates match it, but the fitted hand explains too few
  // of its points (FitStageParams::min_inlier_share), so no hand is reported.
  p.matcher.clusters.hand_share = 1.0;
  HandPoseEstimator largest(only({"palm", "fist"}), p);
  const auto& r = largest.process(frame);
  CHECK(r.track("hand") == nullptr);
  CHECK(r.state == TrackState::empty);
  p.matcher.fit.enabled = false;
  HandPoseEstimator templates_only(only({"palm", "fist"}), p);
  const Track* b = templates_only.process(frame).track("hand");
  REQUIRE(b != nullptr);
  CHECK(b->T_camera_model.translation().z() > 1.2);
  p.matcher.fit.enabled = true;

  p.matcher.clusters.hand_share = 0.0;
  CHECK_THROWS_AS(HandPoseEstimator(only({"palm"}), p), std::invalid_argument);
}

TEST_CASE("thresholds grow with depth as the Kinect's noise does (a hand at 2.5 m)", "[matching]") {
  // At 2.7 m the wall's depth steps are about 2 cm: with fixed 15 mm thresholds the wall
  // comes off only in slabs (its margins, see remove_planes) and the hand falls apart along
  // its own depth steps.
  hs::SceneSpec spec;
  spec.wall_distance = 2.7;
  spec.T_camera_hand = hs::canonical_view(2.5);
  const auto frame = hs::DepthCamera{}.render(hs::make_scene(spec), 2);
  // The share of the hand's points (hand and forearm labels) in the largest cluster.
  const auto hand_share = [&](const HandPoseEstimator& est) {
    const auto& bg = est.background().remaining;
    const auto& labels = est.clusters().labels;
    std::size_t hand = 0, in_largest = 0;
    for (std::size_t i = 0; i < frame.points.size(); ++i) {
      const auto l = frame.labels[i];
      hand += (l == hs::Label::hand || l == hs::Label::arm) && frame.points[i].allFinite() ? 1 : 0;
    }
    for (std::size_t k = 0; k < bg.size(); ++k) {
      const auto l = frame.labels[bg[k]];
      in_largest += labels[k] == 0 && (l == hs::Label::hand || l == hs::Label::arm) ? 1 : 0;
    }
    return static_cast<double>(in_largest) / static_cast<double>(hand);
  };
  EstimatorParams p = gesture_params();
  HandPoseEstimator scaled(only({"palm", "fist"}), p);
  REQUIRE(scaled.process(frame.points).track("hand") != nullptr);
  CHECK(hand_share(scaled) > 0.9);

  p.noise_reference_depth = 0.0;
  HandPoseEstimator fixed(only({"palm", "fist"}), p);
  (void)fixed.process(frame.points);
  CHECK(hand_share(fixed) < 0.75);  // the hand in pieces
  CHECK(scaled.background().planes.size() == 1);
  CHECK(fixed.background().planes.size() == 3);  // the wall and its margins, 2 cm each side

  p.noise_reference_depth = -1.0;
  CHECK_THROWS_AS(HandPoseEstimator(only({"palm"}), p), std::invalid_argument);
  p.noise_reference_depth = 2.0;
  for (const double bad : {0.5, std::nan(""), std::numeric_limits<double>::infinity()}) {
    p.max_noise_scale = bad;
    CHECK_THROWS_WITH(HandPoseEstimator(only({"palm"}), p), Contains("max_noise_scale"));
  }
  // A threshold that the farthest frame's scale would take out of its domain is refused now,
  // not on the frame that needs it.
  p.max_noise_scale = 25.0;
  p.planes.ransac.distance_threshold = 1e307;
  CHECK_THROWS_WITH(HandPoseEstimator(only({"palm"}), p), Contains("distance_threshold"));
}

TEST_CASE("a frame far beyond any camera's range is data, not a parameter error", "[matching]") {
  // The hand frame moved out to a median depth near 1e160 m (a cloud in the wrong units): the
  // depth scale of the thresholds stops at max_noise_scale instead of overflowing.
  const auto frame = frame_of("palm", hs::canonical_view(1.8));
  std::vector<Eigen::Vector3d> far;
  for (const auto& q : frame)
    far.push_back(q.cast<double>() * 1e160);
  HandPoseEstimator est(only({"palm"}), gesture_params());
  FrameResult r;
  REQUIRE_NOTHROW(r = est.process(far));
  CHECK(r.track("hand") == nullptr);
}

TEST_CASE("a table 2.5 m away, a smaller share of the frame, is still background", "[matching]") {
  // The grasping scene at 2.5 m: the table holds 1.6% of the pixels, under the 2% a plane
  // needs at 2 m; the share scales down with the depth as the table's pixels do.
  const auto seq = hs::make_sequence("ball", {.seed = 1, .hand_distance = 2.5, .frames = 1});
  const auto frame = seq.render(0);
  const auto table_left = [&](const EstimatorParams& p) {
    HandPoseEstimator est(all_templates(), p);
    (void)est.process(frame.points);
    std::size_t left = 0, table = 0;
    for (std::size_t i = 0; i < frame.points.size(); ++i)
      table += frame.labels[i] == hs::Label::table && frame.points[i].allFinite() ? 1 : 0;
    for (const auto i : est.background().remaining)
      left += frame.labels[i] == hs::Label::table ? 1 : 0;
    return static_cast<double>(left) / static_cast<double>(table);
  };
  EstimatorParams p;
  p.matcher.mode = MatchMode::grasping;
  CHECK(table_left(p) < 0.05);
  p.noise_reference_depth = 0.0;  // fixed thresholds and share
  CHECK(table_left(p) > 0.5);
}

TEST_CASE("a gesture track's loss bound follows the depth noise down too (a hand at 1.2 m)",
          "[matching][slow]") {
  // The gestures sequence at 1.2 m, from gun (frame 50) into approach_1 (frame 60 on). The
  // right gesture fits there to 2-3 mm; a wrong one left from the change fits to 7-9 mm,
  // inside the 15 mm bound of 1.8 m but not inside 0.44 x 15 mm, the bound at 1.2 m.
  hs::TemplateParams tp;
  tp.distance = 1.2;
  const TemplateSet near = hs::make_templates(tp);
  TemplateSet set;
  for (const char* n : {"gun", "fist", "approach_1"})
    set.add(near.at(n));
  const auto seq = hs::make_sequence("gestures", {.seed = 1, .hand_distance = 1.2});
  const auto share_right = [&](const EstimatorParams& p) {
    HandPoseEstimator est(set, p);
    int right = 0;
    int counted = 0;
    for (std::size_t i = 50; i < 90; ++i) {
      const auto& r = est.process(seq.render(i).points);
      const auto& truth = seq.frames[i].truth;
      if (i < 66 || truth.gesture != "approach_1")
        continue;
      ++counted;
      const Track* h = r.track("hand");
      right += h != nullptr && h->template_name == "approach_1" &&
                       translation_error(*h, truth.T_camera_hand) < 0.01
                   ? 1
                   : 0;
    }
    REQUIRE(counted >= 10);
    return static_cast<double>(right) / counted;
  };
  EstimatorParams p = gesture_params();
  p.matcher.follow.second_start_step = std::numeric_limits<double>::infinity();  // this alone
  p.matcher.recheck.enabled = false;
  p.matcher.follow.confirm_searches = 0;
  p.matcher.scoring.shared_box = false;
  CHECK(share_right(p) > 0.9);
  // The bound held at its 1.8 m value (loss_depth at the hand's depth): the wrong fit stays.
  p.matcher.loss.depth = 1.2;
  CHECK(share_right(p) < 0.5);
  p.matcher.loss.depth = 0.0;
  CHECK_THROWS_WITH(HandPoseEstimator(set, p), Contains("LossParams: score and depth"));
}

namespace {

// The gesture templates alone (Algorithm 2's set), of `from` (the 1.8 m templates unless
// given).
TemplateSet gesture_templates(const TemplateSet& from = all_templates()) {
  TemplateSet set;
  for (const auto& t : from.templates) {
    if (t.kind == TemplateKind::gesture)
      set.add(t);
  }
  return set;
}

}  // namespace

TEST_CASE("a track that slides fast is checked from its last pose (doubled noise)",
          "[matching][slow]") {
  // The gestures sequence with doubled noise, from gun (frame 50) into approach_1 (60 on).
  // After the change the fit slides along the forearm and the constant-velocity start carries
  // it further each frame (11 cm off by frame 80 here) while its score stays inside the bound;
  // ICP from the last pose as a second start keeps it on the hand.
  const TemplateSet set = gesture_templates();
  const auto seq = hs::make_sequence("gestures", {.seed = 3, .noise_scale = 2.0});
  const auto worst_error = [&](const EstimatorParams& p) {
    HandPoseEstimator est(set, p);
    double worst = 0.0;
    for (std::size_t i = 50; i < 80; ++i) {
      const auto& r = est.process(seq.render(i).points);
      const Track* h = r.track("hand");
      REQUIRE(h != nullptr);
      if (i >= 70)
        worst = std::max(worst, translation_error(*h, seq.frames[i].truth.T_camera_hand));
    }
    return worst;
  };
  EstimatorParams p = gesture_params();
  p.matcher.recheck.enabled = false;  // this alone
  p.matcher.follow.confirm_searches = 0;
  p.matcher.scoring.shared_box = false;
  p.matcher.fit.templates_by_fit = false;  // every template on every frame, as recorded
  CHECK(worst_error(p) < 0.03);
  p.matcher.follow.second_start_step = std::numeric_limits<double>::infinity();
  CHECK(worst_error(p) > 0.05);
  p.matcher.follow.second_start_step = 0.0;
  CHECK_THROWS_WITH(HandPoseEstimator(set, p), Contains("second_start_step"));
}

// [slow]: whole sequences twice, 4-5 s in Release; the sanitizer runs leave [slow] out (the
// paths run in the shorter tests too).
TEST_CASE("in a grasp the hidden parts of hand and object are left out of the tracking ICP",
          "[matching][slow]") {
  // The bottle sequence: while the hand closes on the bottle it hides half of it, and the
  // table cuts both; with every correspondence kept (contact_track = track) the bottle's track
  // is dragged by its hidden half and the interaction template does not fit.
  const auto seq = hs::make_sequence("bottle", {.seed = 2, .speed = 3.0});
  struct Outcome {
    int touching = 0, interaction = 0;
    std::vector<double> object_error;
  };
  const auto run = [&](const EstimatorParams& p) {
    HandPoseEstimator est(all_templates(), p);
    Outcome o;
    for (std::size_t i = 0; i < seq.size(); ++i) {
      const auto& r = est.process(seq.render(i).points);
      const auto& truth = seq.frames[i].truth;
      if (!truth.touching)
        continue;
      ++o.touching;
      const Track* h = r.track("hand");
      const Track* obj = r.track("object");
      if (r.state == TrackState::interaction && h != nullptr && h->template_name == "hand_bottle")
        ++o.interaction;
      o.object_error.push_back(obj != nullptr ? translation_error(*obj, truth.T_camera_object)
                                              : std::numeric_limits<double>::infinity());
    }
    std::sort(o.object_error.begin(), o.object_error.end());
    return o;
  };
  EstimatorParams p;
  p.matcher.mode = MatchMode::grasping;
  p.matcher.seed = 2;
  const Outcome robust = run(p);
  REQUIRE(robust.touching > 10);
  CHECK(robust.interaction >= robust.touching * 9 / 10);
  CHECK(robust.object_error[robust.object_error.size() / 2] < 0.01);
  p.matcher.search.contact_track = p.matcher.search.track;
  const Outcome plain = run(p);
  CHECK(plain.interaction < plain.touching * 9 / 10);
  p.matcher.search.contact_track.trim_fraction = 1.0;
  CHECK_THROWS_WITH(HandPoseEstimator(all_templates(), p), Contains("trim_fraction"));
}

TEST_CASE(
    "LabelHysteresis: a clear change switches at once, a lead of the margin in "
    "switch_frames, a small steady lead later",
    "[matching]") {
  constexpr double margin = 0.08;
  constexpr int frames = 2;
  const auto run = [&](const std::vector<std::vector<double>>& seq) {
    LabelHysteresis h;
    std::size_t label = 0;
    std::vector<std::size_t> out;
    for (const auto& scores : seq) {
      label = h.update(label, scores, margin, frames);
      out.push_back(label);
    }
    return out;
  };
  // A clear change: label 1 leads by 30% from frame 1 on (past 0.08 x 2 in one frame); it
  // takes over on frame 1.
  CHECK(run({{1.0, 1.2}, {1.0, 0.7}, {1.0, 0.7}, {1.0, 0.7}}) ==
        std::vector<std::size_t>{0, 1, 1, 1});
  // A lead of 10% a frame: on its second frame (0.2 >= 0.16).
  CHECK(run({{1.0, 1.2}, {1.0, 0.9}, {1.0, 0.9}, {1.0, 0.9}}) ==
        std::vector<std::size_t>{0, 0, 1, 1});
  // A lead of 3% each frame: no single frame passes the margin, the sum does on the 6th frame
  // (0.03 x 6 >= 0.16).
  std::vector<std::vector<double>> steady(8, {1.0, 0.97});
  const auto s = run(steady);
  CHECK(std::find(s.begin(), s.end(), 1u) - s.begin() == 5);
  CHECK(s.back() == 1);
  // A lead that comes and goes (3% ahead, 3% behind) never builds up.
  std::vector<std::vector<double>> flicker;
  for (int i = 0; i < 40; ++i)
    flicker.push_back(i % 2 == 0 ? std::vector<double>{1.0, 0.97} : std::vector<double>{1.0, 1.03});
  const auto f = run(flicker);
  CHECK(std::count(f.begin(), f.end(), 1u) == 0);
  // A third label taking the lead starts its evidence afresh.
  CHECK(run({{1.0, 0.9, 1.5}, {1.0, 1.5, 0.9}, {1.0, 0.9, 1.5}, {1.0, 1.5, 0.9}}) ==
        std::vector<std::size_t>{0, 0, 0, 0});
  // The current label failing, or none yet: the best at once.
  LabelHysteresis h;
  const double inf = std::numeric_limits<double>::infinity();
  CHECK(h.update(0, std::vector<double>{inf, 2.0, 1.0}, margin, frames) == 2);
  CHECK(h.update(LabelHysteresis::none, std::vector<double>{3.0, 2.0}, margin, frames) == 1);
  CHECK_THROWS_WITH(h.update(0, std::vector<double>{1.0}, -1.0, frames), Contains("margin"));
  CHECK_THROWS_WITH(h.update(0, std::vector<double>{1.0}, margin, 0), Contains("frames"));
}

namespace {

// Runs the gestures sequence over frames [from, to) and counts the frames whose hand is
// within 15 mm of the truth.
int frames_on_the_hand(const hs::Sequence& seq, std::size_t from, std::size_t to,
                       const EstimatorParams& p) {
  HandPoseEstimator est(gesture_templates(), p);
  int near = 0;
  for (std::size_t i = from; i < to; ++i) {
    const auto& r = est.process(seq.render(i).points);
    const Track* h = r.track("hand");
    near += h != nullptr && translation_error(*h, seq.frames[i].truth.T_camera_hand) < 0.015;
  }
  return near;
}

}  // namespace

// [slow] as the grasp test above.
TEST_CASE("a track that fits worse than it did is rechecked from its last good pose",
          "[matching][slow]") {
  // The gestures sequence (seed 3) from grasp_bottle (frame 140) into pointing (160 on):
  // halfway through the change no template fits, ICP slides 3-4 cm along the hand, and from
  // there every template fits a little worse than at the truth but well inside the loss
  // bound, so the track stays off. The recheck starts it from its last pose at its level.
  // So with every template registered on every frame and with the fit's subset of them.
  // The fingertips round the bottle, split off the hand at a depth gap, are left out of its
  // cluster here (fragment_reach 0): with them the track no longer slides in this scene
  // (54-56 frames on the hand without the recheck), and the recheck is for tracks that do.
  const auto seq = hs::make_sequence("gestures", {.seed = 3});
  EstimatorParams p = gesture_params();
  p.matcher.seed = 3;
  p.matcher.follow.confirm_searches = 0;  // this alone
  p.matcher.clusters.fragment_reach = 0.0;
  for (const bool by_fit : {false, true}) {
    p.matcher.fit.templates_by_fit = by_fit;
    p.matcher.recheck.enabled = true;
    CHECK(frames_on_the_hand(seq, 140, 200, p) >= 50);
    p.matcher.recheck.enabled = false;
    CHECK(frames_on_the_hand(seq, 140, 200, p) <= 30);
  }
  p.matcher.recheck.ratio = 0.9;
  CHECK_THROWS_WITH(HandPoseEstimator(gesture_templates(), p), Contains("RecheckParams: ratio"));
}

TEST_CASE("a track a full search found is searched for again on the next frames", "[matching]") {
  // Doubled noise (seed 0): the first frame's search picks a hand turned upside down (3.6 cm
  // off), which then tracks at a steady score; a second search on a later frame finds it.
  const auto seq = hs::make_sequence("gestures", {.seed = 0, .noise_scale = 2.0});
  EstimatorParams p = gesture_params();
  p.matcher.seed = 0;
  CHECK(frames_on_the_hand(seq, 0, 15, p) >= 10);
  p.matcher.follow.confirm_searches = 0;
  CHECK(frames_on_the_hand(seq, 0, 15, p) <= 3);
  p.matcher.follow.confirm_searches = -1;
  CHECK_THROWS_WITH(HandPoseEstimator(gesture_templates(), p), Contains("confirm_searches"));
}

TEST_CASE("the gesture templates are scored on the same points: approach_2 at 2.5 m is approach_2",
          "[matching][slow]") {
  // At 2.5 m (seed 3) with each template's score counting only the cluster points inside its
  // own box, the fist, whose box is the narrowest on the thumb's side (to x = 45 mm against
  // approach_2's 61 mm), leaves the cluster's points there uncounted and takes the label from
  // frame 62 on, through approach_1 and every frame of approach_2, 80-99. Scored over the
  // gesture templates' shared width and depth (the same points for all), approach_2 has them.
  // The box alone: no fragment joins the hand's cluster (fragment_reach 0). With them an
  // 11-point fragment on frame 65 moves that frame's fit by 0.04 mm, and on frame 81, where
  // approach_1 fails, approach_3 (7.05 mm) instead of approach_2 (7.20) takes the label and
  // holds it to frame 89: a coin toss between two neighbouring poses, not the box.
  hs::TemplateParams tp;
  tp.distance = 2.5;
  const TemplateSet set = gesture_templates(hs::make_templates(tp));
  const auto seq = hs::make_sequence("gestures", {.seed = 3, .hand_distance = 2.5});
  REQUIRE(seq.frames[80].truth.gesture == "approach_2");
  REQUIRE(seq.frames[99].truth.gesture == "approach_2");
  const auto approach_2 = [&](const EstimatorParams& p) {
    HandPoseEstimator est(set, p);
    int n = 0;
    for (std::size_t i = 60; i < 100; ++i) {
      const Track* h = est.process(seq.render(i).points).track("hand");
      if (i >= 80)
        n += h != nullptr && h->template_name == "approach_2";
    }
    return n;
  };
  EstimatorParams p = gesture_params();
  p.matcher.clusters.fragment_reach = 0.0;
  CHECK(approach_2(p) >= 15);
  p.matcher.scoring.shared_box = false;
  CHECK(approach_2(p) <= 5);
}

TEST_CASE(
    "process(cloud, stamp): the 30 Hz stamps give what frames without a stamp give; a "
    "stamp that is not finite is refused and changes nothing",
    "[matching]") {
  const auto seq = hs::make_sequence("static", {.seed = 2});
  HandPoseEstimator plain(only({"palm", "gun", "fist"}), gesture_params());
  HandPoseEstimator stamped(only({"palm", "gun", "fist"}), gesture_params());
  for (std::size_t i = 0; i < 6; ++i) {
    const auto frame = seq.render(i);
    const Track* a = plain.process(frame.points).track("hand");
    if (i == 3) {
      CHECK_THROWS_WITH(stamped.process(frame.points, std::nan("")), Contains("stamp_s"));
      CHECK_THROWS_AS(stamped.process(frame.points, std::numeric_limits<double>::infinity()),
                      std::invalid_argument);
    }
    CHECK(stamped.matcher().next_stamp() == seq.frames[i].time);
    const Track* b = stamped.process(frame.points, seq.frames[i].time).track("hand");
    REQUIRE(a != nullptr);
    REQUIRE(b != nullptr);
    CHECK(a->template_name == b->template_name);
    CHECK(a->T_camera_model.isApprox(b->T_camera_model, 1e-12));
    CHECK(a->score == b->score);
  }
}

namespace {
double fake_ms = 0.0;
double ticking_clock() {
  return fake_ms += 1.0;
}  // 1 ms a reading
}  // namespace

TEST_CASE("stage timings come from the caller's clock: one reading before and after each stage",
          "[matching]") {
  const auto seq = hs::make_sequence("static", {.seed = 1});
  const auto frame = seq.render(0);
  HandPoseEstimator untimed(only({"palm"}), gesture_params());
  const auto& a = untimed.process(frame.points).timings_ms;
  CHECK(a.planes == 0.0);
  CHECK(a.total == 0.0);
  EstimatorParams p = gesture_params();
  p.clock = ticking_clock;
  HandPoseEstimator timed(only({"palm"}), p);
  const auto& b = timed.process(frame.points).timings_ms;
  CHECK(b.planes == 1.0);
  CHECK(b.clusters == 1.0);
  CHECK(b.matching == 1.0);
  CHECK(b.total == 3.0);
}
