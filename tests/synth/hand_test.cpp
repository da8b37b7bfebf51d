// SPDX-License-Identifier: BSD-3-Clause
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <handpose/synth.hpp>
#include <support/catch.hpp>

using namespace handpose::synth;

namespace {

constexpr double deg = std::numbers::pi / 180.0;

}  // namespace

TEST_CASE("every named pose lies within the joint limits, the paper's among them", "[synth]") {
  const auto& names = HandPose::names();
  for (const char* required :
       {"palm", "fist", "gun", "approach_1", "approach_2", "approach_3", "grasp_ball",
        "grasp_bottle", "pointing", "victory", "thumbs_up", "ok", "pinch", "count_3", "count_4"}) {
    CHECK(std::find(names.begin(), names.end(), required) != names.end());
  }
  // Counting index first, 1, 2 and 5 are poses named already: aliases, not templates.
  CHECK(HandPose::named("count_1").angles == HandPose::named("pointing").angles);
  CHECK(HandPose::named("count_2").angles == HandPose::named("victory").angles);
  CHECK(HandPose::named("count_5").angles == HandPose::named("palm").angles);
  CHECK(std::find(names.begin(), names.end(), "count_1") == names.end());
  // The distinct poses are distinct.
  for (std::size_t a = 0; a < names.size(); ++a) {
    for (std::size_t b = a + 1; b < names.size(); ++b)
      CHECK(HandPose::named(names[a]).angles != HandPose::named(names[b]).angles);
  }
  const JointLimits L = JointLimits::standard();
  for (const auto& n : names) {
    INFO(n);
    const HandPose p = HandPose::named(n);
    CHECK(p.violations(L).empty());
  }
  // The paper's finger limits.
  for (int f = 0; f < 4; ++f) {
    const auto b = static_cast<std::size_t>(static_cast<int>(Dof::index_mcp_flexion) + 4 * f);
    CHECK(L.lo[b] == Approx(0.0));
    CHECK(L.hi[b] == Approx(90 * deg));
    CHECK(L.lo[b + 1] == Approx(-15 * deg));
    CHECK(L.hi[b + 1] == Approx(15 * deg));
    CHECK(L.hi[b + 2] == Approx(110 * deg));
    CHECK(L.hi[b + 3] == Approx(90 * deg));
  }
  CHECK(dof_count == 26);
  CHECK(std::string(dof_name(Dof::thumb_ip)) == "thumb_ip");
  CHECK_THROWS_WITH(HandPose::named("wave"), Contains("unknown pose") && Contains("palm"));
}

TEST_CASE("a pose outside the limits is clamped and reported", "[synth]") {
  HandPose p = HandPose::named("palm");
  p[Dof::index_pip] = 150 * deg;
  p[Dof::ring_mcp_abduction] = -40 * deg;
  p[Dof::thumb_ip] = std::nan("");
  const auto bad = p.violations();
  CHECK(bad == std::vector<Dof>{Dof::index_pip, Dof::ring_mcp_abduction, Dof::thumb_ip});
  const HandModel model;
  std::vector<Dof> clamped;
  const HandPose v = model.valid(p, &clamped);
  CHECK(clamped == bad);
  CHECK(v[Dof::index_pip] == Approx(110 * deg));
  CHECK(v[Dof::ring_mcp_abduction] == Approx(-15 * deg));
  CHECK(std::isfinite(v[Dof::thumb_ip]));
  CHECK(v.violations().empty());
  // The joints are those of the clamped pose.
  const auto a = model.joints(p).fingers[0][3];
  const auto b = model.joints(v).fingers[0][3];
  CHECK((a - b).norm() < 1e-12);
}

TEST_CASE("segment lengths follow the dimensions and the scale", "[synth]") {
  for (const double scale : {1.0, 0.8}) {
    HandDimensions d;
    d.scale = scale;
    const HandModel model(d);
    for (const auto& n : {"palm", "fist", "ok", "grasp_bottle"}) {
      const HandJoints j = model.joints(HandPose::named(n));
      for (std::size_t f = 0; f < 4; ++f) {
        for (std::size_t s = 0; s < 3; ++s) {
          CHECK((j.fingers[f][s + 1] - j.fingers[f][s]).norm() ==
                Approx(d.phalanges[f][s] * scale).epsilon(1e-9));
        }
      }
      for (std::size_t s = 0; s < 3; ++s)
        CHECK((j.thumb[s + 1] - j.thumb[s]).norm() == Approx(d.thumb[s] * scale).epsilon(1e-9));
      // Palm length along the hand's axis: wrist to the middle finger's MCP.
      CHECK((j.fingers[1][0] - j.wrist).y() == Approx(d.palm_length * scale).epsilon(1e-9));
      CHECK(j.all().size() == 22);
    }
  }
  HandDimensions bad;
  bad.finger_radius[2] = 0.0;
  CHECK_THROWS_WITH(HandModel(bad), Contains("HandDimensions"));
}

TEST_CASE("the poses look like their names", "[synth]") {
  const HandModel model;
  const auto tip = [&](const char* n, std::size_t f) {
    return model.joints(HandPose::named(n)).fingers[f][3];
  };
  const auto thumb_tip = [&](const char* n) { return model.joints(HandPose::named(n)).thumb[3]; };
  const double reach = 0.105 / 2 + 0.045 + 0.027 + 0.019;  // palm centre to the middle tip
  // Open palm: fingers straight up (+y), in the palm's plane.
  CHECK(tip("palm", 1).y() == Approx(reach).margin(1e-3));
  CHECK(std::abs(tip("palm", 1).z()) < 1e-9);
  // Fist: every fingertip back near the palm, in front of it.
  for (std::size_t f = 0; f < 4; ++f) {
    CHECK(tip("fist", f).y() < 0.06);
    CHECK(tip("fist", f).z() > 0.0);
  }
  // Gun and pointing: the index straight, the others curled.
  CHECK(tip("gun", 0).y() > 0.12);
  CHECK(tip("gun", 1).y() < 0.06);
  // Victory: index and middle up and apart.
  CHECK(tip("victory", 0).y() > 0.12);
  CHECK(tip("victory", 1).y() > 0.12);
  CHECK(tip("victory", 2).y() < 0.06);
  CHECK((tip("victory", 0) - tip("victory", 1)).norm() > 0.04);
  // OK and pinch: the thumb tip meets the index tip (within the two fingers' radii).
  CHECK((thumb_tip("ok") - tip("ok", 0)).norm() < 0.02);
  CHECK((thumb_tip("pinch") - tip("pinch", 0)).norm() < 0.02);
  // Thumbs up: the fist with its thumb straight and standing out from the index's side (+x)
  // by more than 5 cm, where the fist's own thumb lies folded across the fingers.
  CHECK(thumb_tip("thumbs_up").x() > tip("thumbs_up", 0).x() + 0.05);
  CHECK(thumb_tip("fist").x() < tip("fist", 0).x());
  for (std::size_t f = 0; f < 4; ++f)
    CHECK(tip("thumbs_up", f) == tip("fist", f));
  // Approach poses close step by step.
  const auto spread = [&](const char* n) { return (thumb_tip(n) - tip(n, 1)).norm(); };
  CHECK(spread("approach_1") > spread("approach_2"));
  CHECK(spread("approach_2") > spread("approach_3"));
}

TEST_CASE("the forearm follows the wrist DoFs", "[synth]") {
  const HandModel model;
  HandPose p = HandPose::named("palm");
  const HandJoints straight = model.joints(p);
  CHECK((straight.elbow - straight.wrist).normalized().isApprox(Eigen::Vector3d(0, -1, 0), 1e-12));
  p[Dof::wrist_flexion] = -60 * deg;  // extension: the forearm behind the back of the hand
  const HandJoints bent = model.joints(p);
  const Eigen::Vector3d dir = (bent.elbow - bent.wrist).normalized();
  CHECK(dir.z() < -0.8);
  CHECK((bent.fingers[1][3] - straight.fingers[1][3]).norm() <
        1e-12);  // the hand's shape is the same
}

TEST_CASE("a population of hands: seeded, within its spreads, each hand its own", "[synth]") {
  const HandDimensions standard;
  const PopulationParams p;
  double smallest = 10.0, largest = 0.0;
  for (std::size_t k = 0; k < 200; ++k) {
    const HandDimensions d = population_hand(7, k);
    CHECK_NOTHROW(d.validate());
    smallest = std::min(smallest, d.scale);
    largest = std::max(largest, d.scale);
    CHECK(d.scale >= p.min_scale);
    CHECK(d.scale <= p.max_scale);
    CHECK(std::abs(d.palm_width / standard.palm_width - 1.0) <= p.palm);
    CHECK(std::abs(d.palm_length / standard.palm_length - 1.0) <= p.palm);
    for (std::size_t f = 0; f < 4; ++f) {
      const double r = d.phalanges[f][0] / standard.phalanges[f][0];
      CHECK(std::abs(r - 1.0) <= p.fingers);
      // A finger's phalanges keep their proportions.
      CHECK(d.phalanges[f][2] / standard.phalanges[f][2] == Approx(r));
    }
    CHECK(std::abs(d.thumb_radius / standard.thumb_radius - 1.0) <= p.radius);
  }
  // The draws fill the range: sizes near both ends.
  CHECK(smallest < 0.88);
  CHECK(largest > 1.12);
  // The same (seed, index), the same hand; another index or seed, another hand.
  CHECK(population_hand(7, 3).palm_width == population_hand(7, 3).palm_width);
  CHECK(population_hand(7, 3).scale != population_hand(7, 4).scale);
  CHECK(population_hand(7, 3).scale != population_hand(8, 3).scale);
  // No spread: the standard hand at the one size.
  const HandDimensions same = population_hand(1, 0, {1.0, 1.0, 0.0, 0.0, 0.0});
  CHECK(same.scale == 1.0);
  CHECK(same.palm_width == standard.palm_width);
  CHECK(same.phalanges[1][1] == standard.phalanges[1][1]);
  CHECK_THROWS_WITH(population_hand(1, 0, {1.2, 0.9}), Contains("min_scale"));
  CHECK_THROWS_WITH(population_hand(1, 0, {0.85, 1.15, -0.1}), Contains("palm"));
  CHECK_THROWS_WITH(population_hand(1, 0, {0.85, 1.15, 0.1, 0.6}), Contains("fingers"));
  CHECK_THROWS_WITH(population_hand(1, 0, {0.85, 1.15, 0.1, 0.1, std::nan("")}),
                    Contains("radius"));
}
