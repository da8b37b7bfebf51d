// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// The parts of matching/ on hand-made clusters, templates and candidates.
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <handpose/matching.hpp>
#include <support/catch.hpp>

using namespace handpose;

namespace {

// A grid of nx x ny points, `step` apart, in the plane z = z0, its corner at (x0, y0).
std::vector<Eigen::Vector3f> patch(float x0, float y0, float z0, int nx, int ny,
                                   float step = 0.005f) {
  std::vector<Eigen::Vector3f> out;
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j)
      out.emplace_back(x0 + step * static_cast<float>(i), y0 + step * static_cast<float>(j), z0);
  }
  return out;
}

// The clouds one after another, with their labels as a Clustering (label i for cloud i).
struct LabelledFrame {
  std::vector<Eigen::Vector3f> points;
  Clustering clustering;
};

LabelledFrame label(const std::vector<std::vector<Eigen::Vector3f>>& clouds) {
  LabelledFrame f;
  for (std::size_t l = 0; l < clouds.size(); ++l) {
    for (const auto& q : clouds[l]) {
      f.points.push_back(q);
      f.clustering.labels.push_back(static_cast<std::int32_t>(l));
    }
    f.clustering.sizes.push_back(clouds[l].size());
  }
  f.clustering.cluster_count = static_cast<int>(clouds.size());
  return f;
}

Template flat_template(const char* name, int nx, int ny) {
  Template t;
  t.name = name;
  t.kind = TemplateKind::gesture;
  t.cloud = patch(0.0f, 0.0f, 0.0f, nx, ny);
  return t;
}

Candidate fit(const char* name, double score, double z = 1.8, double fitness = 1.0) {
  Candidate c;
  c.template_name = name;
  c.score = score;
  c.rmse = score;
  c.fitness = fitness;
  c.T_camera_model.translation() = Eigen::Vector3d(0.0, 0.0, z);
  return c;
}

}  // namespace

TEST_CASE("FrameClusters: small and wide clusters are left out; the nearest large one starts",
          "[matching][parts]") {
  // 0: a hand-sized patch at 1.5 m; 1: a larger one at 2 m; 2: too few points; 3: a wall.
  const auto f = label({patch(0.0f, 0.0f, 1.5f, 12, 12), patch(0.3f, 0.0f, 2.0f, 20, 20),
                        patch(0.0f, 0.3f, 1.0f, 5, 5), patch(-1.0f, -1.0f, 2.5f, 50, 50, 0.04f)});
  FrameClusters fc;
  fc.gather(f.points, {}, f.clustering, false);
  REQUIRE(fc.size() == 2);
  CHECK(fc.cluster_count() == 2);
  CHECK(fc[0].id == 0);
  CHECK(fc[1].id == 1);
  CHECK(fc[0].extent == Approx(0.055).margin(1e-6));
  CHECK(fc[0].centroid.z() == Approx(1.5));
  CHECK(fc.index_of(1) == 1);
  CHECK(fc.index_of(3) == -1);
  // 144 points against 400: above the 25% share, and nearer.
  CHECK(fc.search_start() == 0);
  CHECK(fc.search_start(0) == 1);
  // With a share of 1 the largest starts.
  FrameClusters largest({.hand_share = 1.0});
  largest.gather(f.points, {}, f.clustering, false);
  CHECK(largest.search_start() == 1);
  // Nearest by centroid, within a bound.
  CHECK(fc.nearest(Eigen::Vector3d(0.03, 0.03, 1.5), 0.1) == 0);
  CHECK(fc.nearest(Eigen::Vector3d(0.03, 0.03, 1.5), 0.1, 0) == -1);
  CHECK(fc.nearest(Eigen::Vector3d(0.0, 0.0, 0.5), 0.1) == -1);
}

TEST_CASE("FrameClusters: a fragment near a cluster joins the nearest one; a far one is left out",
          "[matching][parts]") {
  // 0 and 1: clusters at 1.5 m; 2: a fragment 2.5 cm off 0 (a finger split off at a depth
  // gap); 3: a fragment 1 cm off 1 and 21 cm off 0; 4: a fragment 14.5 cm off either.
  const auto f = label({patch(0.0f, 0.0f, 1.5f, 12, 12), patch(0.3f, 0.0f, 1.5f, 20, 20),
                        patch(0.0f, 0.07f, 1.52f, 5, 5), patch(0.27f, 0.0f, 1.5f, 5, 5),
                        patch(0.0f, 0.2f, 1.5f, 5, 5)});
  FrameClusters fc;
  fc.gather(f.points, {}, f.clustering, false);
  REQUIRE(fc.size() == 2);
  CHECK(fc[0].id == 0);
  CHECK(fc[1].id == 1);
  REQUIRE(fc[0].points.size() == 144 + 25);
  CHECK(fc[1].points.size() == 400 + 25);
  // The fragment's points follow the cluster's own, and the cluster is measured with them.
  CHECK(fc[0].points[144].isApprox(Eigen::Vector3f(0.0f, 0.07f, 1.52f)));
  CHECK(fc[0].extent == Approx(0.09).margin(1e-6));
  CHECK(fc[0].centroid.z() == Approx((144 * 1.5 + 25 * 1.52) / 169.0));
  // Searched with them: a template on the fragment lies on the cluster.
  CHECK(fc[0].target->any_within(Eigen::Vector3d(0.01, 0.08, 1.52), 0.001));
  // Within a reach of 1 cm only the fragment 1 cm off joins; with none, no fragment does.
  FrameClusters close({.fragment_reach = 0.012});
  close.gather(f.points, {}, f.clustering, false);
  CHECK(close[0].points.size() == 144);
  CHECK(close[1].points.size() == 425);
  FrameClusters none({.fragment_reach = 0.0});
  none.gather(f.points, {}, f.clustering, false);
  CHECK(none[0].points.size() == 144);
  CHECK(none[1].points.size() == 400);
  CHECK(none[0].extent == Approx(0.055).margin(1e-6));
}

TEST_CASE("FrameClusters: a template placed on a cluster is held by it", "[matching][parts]") {
  const auto f = label({patch(0.0f, 0.0f, 1.5f, 12, 12), patch(0.3f, 0.0f, 1.5f, 12, 12)});
  FrameClusters fc;
  fc.gather(f.points, {}, f.clustering, false);
  const auto model = patch(0.0f, 0.0f, 0.0f, 10, 10);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0.3, 0.0, 1.5);
  CHECK(fc.holding(model, T) == 1);
  CHECK(fc.holding(model, T, 1) == -1);  // the other is 25 cm away
  T.translation() = Eigen::Vector3d(0.0, 0.0, 1.8);
  CHECK(fc.holding(model, T) == -1);  // 30 cm in front of both
}

TEST_CASE("FrameClusters: a wide cluster on a frame without background gets its front",
          "[matching][parts]") {
  // A 'body' 60 cm wide at 1 m, and a 'hand' patch 20 cm before its left edge.
  auto body = patch(0.0f, 0.0f, 1.0f, 60, 60, 0.01f);
  const auto hand = patch(0.0f, 0.0f, 0.8f, 10, 10);
  body.insert(body.end(), hand.begin(), hand.end());
  const auto f = label({body});
  FrameClusters fc({.crop_geodesic = false});
  fc.gather(f.points, {}, f.clustering, true);
  REQUIRE(fc.size() == 2);
  CHECK(fc.cluster_count() == 1);
  CHECK(fc[1].front);
  CHECK(fc[1].id == 0);
  // The front holds the hand and what of the body lies within 15 cm of its nearest point.
  CHECK(fc[1].points.size() < fc[0].points.size() / 4);
  CHECK(fc.search_start() == 1);  // the wide cluster itself is no hand
  // Without the crop, the body is a cluster like any other.
  fc.gather(f.points, {}, f.clustering, false);
  CHECK(fc.size() == 1);
  CHECK(fc.search_start() == 0);
}

TEST_CASE("TemplateScorer: a template on its own points scores 0; the box leaves out the rest",
          "[matching][parts]") {
  TemplateSet set;
  set.add(flat_template("small", 8, 8));
  set.add(flat_template("wide", 16, 8));
  TemplateScorer scorer(set, {.model_points = 0});
  CHECK(scorer[0].cloud.size() == 64);
  CHECK(scorer[0].reach == Approx(std::sqrt(2.0) * 0.0175).epsilon(1e-5));
  // A cluster of the wide patch: the small template covers only half of it.
  const auto f = label({patch(0.0f, 0.0f, 1.0f, 16, 8)});
  FrameClusters fc;
  fc.gather(f.points, {}, f.clustering, false);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation().z() = 1.0;
  IcpResult r;
  r.status = Status::ok;
  r.T_target_source = T;
  r.rmse = 0.0;
  r.fitness = 1.0;
  CHECK(scorer.judge(1, fc[0], r).score == Approx(0.0).margin(1e-6));
  const double small_open = scorer.judge(0, fc[0], r).score;
  // Boxed, the small template's far side lies beyond its box and its margin: only the
  // columns within 1 cm of it count against it.
  const double boxed = scorer.uncovered_ms(0, fc[0], T, true);
  const double whole = scorer.uncovered_ms(0, fc[0], T, false);
  CHECK(boxed > 0.0);
  CHECK(boxed < whole);
  CHECK(small_open == Approx(std::sqrt(boxed / 2.0)));
  // Sharing the boxes across x gives the small one the wide one's width: it pays for all.
  const std::size_t both[] = {0, 1};
  scorer.share_box(both);
  CHECK(scorer[0].box.max().x() == Approx(scorer[1].box.max().x()));
  CHECK(scorer[0].box.max().y() == Approx(0.035));
  CHECK(scorer.uncovered_ms(0, fc[0], T, true) == Approx(whole));
  // The paper's score is the RMSE alone.
  const TemplateScorer paper(set, {.score = MatchScore::rmse, .model_points = 0});
  r.rmse = 0.004;
  CHECK(paper.judge(0, fc[0], r).score == 0.004);
  // A failed registration scores infinity.
  r.status = Status::too_few_points;
  CHECK(std::isinf(scorer.judge(0, fc[0], r).score));
}

TEST_CASE("CandidateSet: the best, the probabilities, and keep_better", "[matching][parts]") {
  CandidateSet cs({fit("a", 0.004), fit("b", 0.002), fit("c", 0.002),
                   fit("d", std::numeric_limits<double>::infinity())});
  CHECK(cs.best == 1);  // the first of equals
  CHECK(cs.best_fit().template_name == "b");
  double sum = 0.0;
  for (const auto& c : cs.fits)
    sum += c.probability;
  CHECK(sum == Approx(1.0));
  CHECK(cs.fits[0].probability == Approx(cs.fits[1].probability / 2.0));
  CHECK(cs.fits[3].probability < 1e-6);
  CHECK_FALSE(cs.keep_better(CandidateSet({fit("e", 0.002)})));  // equal: kept
  CHECK(cs.best_fit().template_name == "b");
  CHECK(cs.keep_better(CandidateSet({fit("f", 0.003), fit("g", 0.001)})));
  CHECK(cs.fits.size() == 2);
  CHECK(cs.best_fit().template_name == "g");
}

TEST_CASE("TrackMemory: constant velocity over the frames, and a restart forgets it",
          "[matching][parts]") {
  TrackMemory m;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  m.remember(2, T, true, 0.0);  // a first pose: no velocity yet
  CHECK(m.active);
  CHECK(m.tpl == 2);
  CHECK_FALSE(m.has_velocity);
  CHECK(m.predicted(true).isApprox(T));
  T.translation() = Eigen::Vector3d(0.01, 0.0, 0.0);
  m.remember(2, T, true, 0.1);
  REQUIRE(m.has_velocity);
  CHECK(m.seen_s == 0.1);
  CHECK(m.predicted(true).translation().x() == Approx(0.02));
  CHECK(m.predicted(false).translation().x() == Approx(0.01));
  m.missing = 2;  // two frames unseen: three steps ahead
  CHECK(m.predicted(true).translation().x() == Approx(0.04));
  m.level = 0.005;
  m.worse = 2;
  m.restart_keeping_level(1, T, 0.2);
  CHECK_FALSE(m.has_velocity);
  CHECK(m.missing == 0);
  CHECK(m.level == 0.005);
  CHECK(m.worse == 2);
  CHECK(m.seen_s == 0.2);
  m.remember(1, T, false, 0.3);
  CHECK(m.level == 0.0);
  CHECK(m.worse == 0);
}

TEST_CASE("LossTest: the bound follows the depth noise for gestures, and motion is bounded",
          "[matching][parts]") {
  TemplateSet set;
  set.add(flat_template("palm", 4, 4));
  Template ball = flat_template("ball", 4, 4);
  ball.kind = TemplateKind::object;
  set.add(ball);
  const LossParams p;  // 15 mm at 1.8 m
  const LossTest loss(p, true, set);
  CHECK(loss.believable(fit("palm", 0.014)));
  CHECK_FALSE(loss.believable(fit("palm", 0.016)));
  // At 1.2 m the noise is (1.2 / 1.8)^2 of it: so is the bound (6.7 mm) ...
  CHECK(loss.believable(fit("palm", 0.0065, 1.2)));
  CHECK_FALSE(loss.believable(fit("palm", 0.0068, 1.2)));
  // ... but never below 0.3 of it (4.5 mm) ...
  CHECK(loss.believable(fit("palm", 0.0044, 0.5)));
  CHECK_FALSE(loss.believable(fit("palm", 0.0046, 0.5)));
  // ... and an object's bound only grows, as every bound does in a grasping scene.
  CHECK(loss.believable(fit("ball", 0.014, 0.9)));
  const LossTest grasping(p, false, set);
  CHECK(grasping.believable(fit("palm", 0.014, 0.9)));
  CHECK_FALSE(grasping.believable(fit("palm", 0.016, 0.9)));
  CHECK(loss.believable(fit("palm", 0.03, 3.0)));              // (3/1.8)^2 x 15 mm = 42 mm
  CHECK_FALSE(loss.believable(fit("palm", 0.004, 1.8, 0.4)));  // too few matched points
  CHECK_FALSE(loss.believable(fit("palm", std::numeric_limits<double>::infinity())));
  // 4 m/s: 13 cm in 1/30 s, twice that in 2/30 s.
  TrackMemory m;
  m.remember(0, Eigen::Isometry3d::Identity(), false, 0.0);
  Eigen::Isometry3d pred = Eigen::Isometry3d::Identity();
  pred.translation().z() = 1.8 - 0.12;
  CHECK(loss.believable(fit("palm", 0.005), m, pred, 1.0 / 30.0));
  pred.translation().z() = 1.8 - 0.14;
  CHECK_FALSE(loss.believable(fit("palm", 0.005), m, pred, 1.0 / 30.0));
  CHECK(loss.believable(fit("palm", 0.005), m, pred, 2.0 / 30.0));
  // Switched off, any finite fit is believable.
  const LossParams off{.enabled = false};
  const LossTest none(off, true, set);
  CHECK(none.believable(fit("palm", 1.0), m, Eigen::Isometry3d::Identity(), 0.0));
  CHECK_FALSE(none.believable(fit("palm", std::numeric_limits<double>::infinity())));
}

TEST_CASE("MatcherParams: the defaults, group by group", "[matching][parts]") {
  const MatcherParams p;
  CHECK(p.mode == MatchMode::automatic);
  CHECK(p.gestures.empty());
  CHECK(p.approach == std::vector<std::string>{"approach_1", "approach_2", "approach_3"});
  CHECK(p.seed == 0);
  CHECK(p.num_threads == 1);
  const ClusterParams& c = p.clusters;
  CHECK(c.min_points == 100);
  CHECK(c.max_extent == 0.7);
  CHECK(c.hand_share == 0.25);
  CHECK(c.crop_extent == 0.45);
  CHECK(c.crop_radius == 0.15);
  CHECK(c.crop_geodesic);
  CHECK(c.geodesic_cell == 0.02);
  CHECK(c.geodesic_link == 2.0);
  CHECK(c.fragment_reach == 0.06);
  CHECK(c.hold_distance == 0.02);
  CHECK(c.hold_samples == 64);
  CHECK(c.hold_share == 0.25);
  const ScoreParams& sc = p.scoring;
  CHECK(sc.score == MatchScore::symmetric);
  CHECK(sc.model_points == 400);
  CHECK(sc.data_points == 800);
  CHECK(sc.box_margin == 0.01);
  CHECK(sc.shared_box);
  const SearchParams& se = p.search;
  CHECK(se.stochastic.restarts == 50);
  CHECK(se.track.max_iterations == 30);
  CHECK(se.track.tolerance == 1e-4);
  CHECK(se.track.max_correspondence_distance == 0.05);
  CHECK(se.track.trim_fraction == 0.0);
  CHECK(se.contact_track.max_iterations == 30);
  CHECK(se.contact_track.tolerance == 1e-4);
  CHECK(se.contact_track.max_correspondence_distance == 0.02);
  CHECK(se.contact_track.trim_fraction == 0.2);
  CHECK(se.around_rotation == Approx(30.0 * std::numbers::pi / 180.0));
  CHECK(se.around_translation_sigma == 0.03);
  const FollowParams& f = p.follow;
  CHECK(f.predict);
  CHECK(f.second_start_step == 0.02);
  CHECK(f.confirm_searches == 2);
  CHECK(f.local_reinit);
  CHECK(f.coast_frames == 3);
  CHECK(f.association_reach == 0.15);
  const LossParams& l = p.loss;
  CHECK(l.enabled);
  CHECK(l.score == 0.015);
  CHECK(l.depth == 1.8);
  CHECK(l.min_scale == 0.3);
  CHECK(l.min_fitness == 0.5);
  CHECK(l.max_speed == 4.0);
  const RecheckParams& r = p.recheck;
  CHECK(r.enabled);
  CHECK(r.ratio == 1.15);
  CHECK(r.frames == 3);
  CHECK(r.patience == 15);
  CHECK(r.level_rate == 0.1);
  CHECK(p.label.enabled);
  CHECK(p.label.margin == 0.08);
  CHECK(p.label.frames == 2);
  CHECK(p.grasp.max_clusters == 4);
  CHECK(p.grasp.interaction_retry == 5);
  CHECK(p.grasp.held_slide == 0.03);
  CHECK(PoseMatcher::frame_rate == 30.0);
  CHECK_NOTHROW(p.validate());
}

TEST_CASE("MatcherParams: a field out of its domain is named with its group", "[matching][parts]") {
  const auto refused = [](auto&& change, const char* message) {
    MatcherParams p;
    change(p);
    CHECK_THROWS_WITH(p.validate(), Contains(message));
  };
  refused([](MatcherParams& p) { p.num_threads = -1; }, "MatcherParams: num_threads");
  refused([](MatcherParams& p) { p.clusters.hand_share = 0.0; }, "ClusterParams: hand_share");
  refused([](MatcherParams& p) { p.clusters.hold_samples = 0; }, "ClusterParams: hold_samples");
  refused([](MatcherParams& p) { p.clusters.geodesic_cell = std::nan(""); },
          "ClusterParams: geodesic_cell");
  refused([](MatcherParams& p) { p.clusters.fragment_reach = -0.01; },
          "ClusterParams: fragment_reach");
  refused([](MatcherParams& p) { p.clusters.fragment_reach = std::nan(""); },
          "ClusterParams: fragment_reach");
  refused(
      [](MatcherParams& p) { p.clusters.fragment_reach = std::numeric_limits<double>::infinity(); },
      "ClusterParams: fragment_reach");
  refused([](MatcherParams& p) { p.scoring.data_points = 0; }, "ScoreParams: data_points");
  refused([](MatcherParams& p) { p.scoring.box_margin = -0.01; }, "ScoreParams: box_margin");
  refused([](MatcherParams& p) { p.search.around_translation_sigma = -1.0; },
          "SearchParams: around_translation_sigma");
  refused([](MatcherParams& p) { p.search.track.max_iterations = -1; }, "IcpParams");
  refused([](MatcherParams& p) { p.follow.coast_frames = -1; }, "FollowParams: confirm_searches");
  refused(
      [](MatcherParams& p) {
        p.follow.association_reach = std::numeric_limits<double>::infinity();
      },
      "FollowParams: association_reach");
  refused([](MatcherParams& p) { p.loss.max_speed = 0.0; }, "LossParams: max_speed");
  refused([](MatcherParams& p) { p.loss.min_scale = 2.0; }, "LossParams: min_scale");
  refused([](MatcherParams& p) { p.recheck.level_rate = 0.0; }, "RecheckParams: level_rate");
  refused([](MatcherParams& p) { p.label.frames = 0; }, "LabelParams");
  refused([](MatcherParams& p) { p.grasp.max_clusters = 0; }, "GraspParams: max_clusters");
  refused([](MatcherParams& p) { p.grasp.held_slide = std::nan(""); }, "GraspParams: held_slide");
}
