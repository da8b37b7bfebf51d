// SPDX-License-Identifier: BSD-3-Clause
#include <set>
#include <string>

#include <handpose/model/hand_model.hpp>
#include <handpose/synth/hand.hpp>
#include <support/catch.hpp>

using handpose::Handedness;
using handpose::HandJoints;
using handpose::HandModel;
using handpose::HandPart;
using handpose::HandPose;

TEST_CASE("HandJoints::keypoints: the 21 in the common order", "[model]") {
  const HandJoints j = HandModel().joints(HandPose::named("ok"));
  const auto k = j.keypoints();
  REQUIRE(k.size() == 21);
  CHECK(k[0] == j.wrist);
  for (std::size_t i = 0; i < 4; ++i)
    CHECK(k[1 + i] == j.thumb[i]);  // CMC, MCP, IP, tip
  for (std::size_t f = 0; f < 4; ++f) {
    for (std::size_t i = 0; i < 4; ++i)
      CHECK(k[5 + 4 * f + i] == j.fingers[f][i]);  // index..little: MCP, PIP, DIP, tip
  }
  const auto& names = handpose::keypoint_names();
  CHECK(std::string(names[0]) == "wrist");
  CHECK(std::string(names[4]) == "thumb_tip");
  CHECK(std::string(names[8]) == "index_tip");
  CHECK(std::string(names[20]) == "little_tip");
  CHECK(std::set<std::string>(names.begin(), names.end()).size() == 21);
}

TEST_CASE("A left hand is the mirrored right hand", "[model]") {
  const HandModel right;
  const HandModel left({}, handpose::JointLimits::standard(), Handedness::left);
  CHECK(right.handedness() == Handedness::right);
  CHECK(left.handedness() == Handedness::left);
  for (const auto& name : HandPose::names()) {
    const HandPose pose = HandPose::named(name);
    const auto kr = right.joints(pose).keypoints();
    const auto kl = left.joints(pose).keypoints();
    for (std::size_t i = 0; i < kr.size(); ++i) {
      CHECK(kl[i].x() == -kr[i].x());
      CHECK(kl[i].y() == kr[i].y());
      CHECK(kl[i].z() == kr[i].z());
    }
    const auto sr = right.surface(pose);
    const auto sl = left.surface(pose);
    REQUIRE(sl.size() == sr.size());
    for (std::size_t i = 0; i < sr.size(); ++i) {
      CHECK(sl[i].shape == sr[i].shape);
      CHECK(sl[i].a == Eigen::Vector3d(-sr[i].a.x(), sr[i].a.y(), sr[i].a.z()));
      CHECK(sl[i].b == Eigen::Vector3d(-sr[i].b.x(), sr[i].b.y(), sr[i].b.z()));
      CHECK(sl[i].radius == sr[i].radius);
      CHECK(sl[i].half == sr[i].half);
      CHECK(sl[i].forearm == sr[i].forearm);
    }
  }
  // The right hand's thumb is on +x, the left's on -x, palm facing +z in both.
  const auto open = HandPose::named("palm");
  CHECK(right.joints(open).thumb[3].x() > 0.03);
  CHECK(left.joints(open).thumb[3].x() < -0.03);
}

TEST_CASE("The hand's surface: the palm, 15 phalanges and the forearm, within its scale",
          "[model]") {
  const HandModel model;
  const auto parts = model.surface(HandPose::named("palm"));
  REQUIRE(parts.size() == 4 + 15 + 1);
  CHECK(parts[0].shape == HandPart::Shape::box);
  CHECK(parts[3].shape == HandPart::Shape::ellipsoid);
  CHECK(parts.back().forearm);
  for (std::size_t i = 0; i + 1 < parts.size(); ++i)
    CHECK_FALSE(parts[i].forearm);
  CHECK(model.surface(HandPose::named("palm"), false).size() == parts.size() - 1);
  // A larger hand's parts are the same parts scaled about the palm's centre.
  handpose::HandDimensions big;
  big.scale = 1.2;
  const auto scaled = HandModel(big).surface(HandPose::named("palm"));
  for (std::size_t i = 0; i < parts.size(); ++i) {
    CHECK((scaled[i].a - 1.2 * parts[i].a).norm() < 1e-12);
    CHECK(scaled[i].radius == Approx(1.2 * parts[i].radius));
  }
  // synth renders the same parts: one primitive each, the forearm labelled arm.
  const auto scene = handpose::synth::hand_primitives(model, HandPose::named("palm"));
  REQUIRE(scene.primitives.size() == parts.size());
  CHECK(scene.primitives.back().label() == handpose::synth::Label::arm);
  CHECK(scene.primitives.front().label() == handpose::synth::Label::hand);
}
