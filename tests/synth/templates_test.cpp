// SPDX-License-Identifier: BSD-3-Clause
#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include <handpose/cloud.hpp>
#include <handpose/registration.hpp>
#include <handpose/search.hpp>
#include <handpose/synth.hpp>
#include <support/catch.hpp>

using namespace handpose::synth;
using handpose::TemplateKind;

namespace {

// A noise-free template set rendered once for the whole file.
const handpose::TemplateSet& templates() {
  static const handpose::TemplateSet t = make_templates();
  return t;
}

handpose::Template user_template(std::string name, std::vector<Eigen::Vector3f> cloud,
                                 TemplateKind kind = TemplateKind::gesture) {
  handpose::Template t;
  t.name = std::move(name);
  t.kind = kind;
  t.cloud = std::move(cloud);
  return t;
}

Eigen::Vector3d centroid(const std::vector<Eigen::Vector3f>& pts) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : pts)
    c += p.cast<double>();
  return c / static_cast<double>(pts.size());
}

}  // namespace

TEST_CASE("make_templates: every gesture, both objects and both interactions", "[synth]") {
  const auto& set = templates();
  for (const auto& n : HandPose::names()) {
    INFO(n);
    const auto& t = set.at(n);
    CHECK(t.kind == TemplateKind::gesture);
    CHECK(t.cloud.size() > 500);
    // In the hand frame: the points lie on the hand (palm centre at the origin, fingers up).
    const Eigen::Vector3d c = centroid(t.cloud);
    CHECK(c.norm() < 0.08);
    CHECK(t.T_camera_model.isApprox(template_view(n, 1.8)));
  }
  CHECK(set.at("ball").kind == TemplateKind::object);
  CHECK(set.at("bottle").kind == TemplateKind::object);
  CHECK(set.at("hand_ball").kind == TemplateKind::interaction);
  CHECK(set.at("hand_bottle").kind == TemplateKind::interaction);
  CHECK(set.size() == HandPose::names().size() + 4);
  CHECK(set.of_kind(TemplateKind::object).size() == 2);
  // The ball's points lie on its sphere (the object frame is centred on it).
  for (const auto& p : set.at("ball").cloud)
    CHECK(p.norm() == Approx(0.045).margin(1e-4));
  // The bottle stands along its +y: about 210 mm of it.
  float lo = 1e9f, hi = -1e9f;
  for (const auto& p : set.at("bottle").cloud) {
    lo = std::min(lo, p.y());
    hi = std::max(hi, p.y());
  }
  CHECK(hi - lo == Approx(0.21).margin(0.01));
  // Placed by T_camera_model, a template lies where it was seen: 1.8 m away.
  const auto& palm = set.at("palm");
  const Eigen::Vector3d at = palm.T_camera_model * centroid(palm.cloud);
  CHECK(at.z() == Approx(1.8).margin(0.03));
  CHECK_THROWS_WITH(set.at("wave"), Contains("no template named"));
}

TEST_CASE("the rendered open hand has the hand's dimensions", "[synth]") {
  const auto& palm = templates().at("palm").cloud;
  const HandDimensions d;
  float ylo = 1e9f, yhi = -1e9f;
  for (const auto& p : palm) {
    ylo = std::min(ylo, p.y());
    yhi = std::max(yhi, p.y());
  }
  // Wrist edge of the palm to the middle fingertip.
  const double length = d.palm_length / 2 + d.palm_length / 2 + d.phalanges[1][0] +
                        d.phalanges[1][1] + d.phalanges[1][2];
  CHECK(static_cast<double>(yhi - ylo) == Approx(length).margin(0.004));
  // The palm's breadth across a row below the knuckles, the thumb folded in (count_4).
  float xlo = 1e9f, xhi = -1e9f;
  for (const auto& p : templates().at("count_4").cloud) {
    if (p.y() > -0.03f && p.y() < -0.02f) {
      xlo = std::min(xlo, p.x());
      xhi = std::max(xhi, p.x());
    }
  }
  CHECK(static_cast<double>(xhi - xlo) == Approx(d.palm_width).margin(0.004));
  // A smaller hand renders smaller.
  TemplateParams small;
  small.hand.scale = 0.8;
  const auto s = make_templates(small).at("palm").cloud;
  float sylo = 1e9f, syhi = -1e9f;
  for (const auto& p : s) {
    sylo = std::min(sylo, p.y());
    syhi = std::max(syhi, p.y());
  }
  CHECK(static_cast<double>(syhi - sylo) == Approx(0.8 * length).margin(0.005));
}

TEST_CASE("ICP tells the gestures apart: a wrong template scores well above the noise", "[synth]") {
  // A noisy Kinect view of the open hand, in the hand frame.
  TemplateParams noisy;
  noisy.noisy = true;
  noisy.seed = 3;
  const auto data = make_templates(noisy).at("palm").cloud;
  const handpose::KdTree tree(data);
  // Aligned by ICP, then the RMSE both ways: template -> data and data -> template (a compact
  // wrong template can hide inside the data's surface; the data it leaves uncovered cannot).
  const auto fit = [&](const char* name) {
    const auto& model = templates().at(name).cloud;
    const auto r = handpose::icp(model, tree);
    std::vector<Eigen::Vector3f> moved;
    for (const auto& p : model)
      moved.push_back((r.T_target_source * p.cast<double>()).cast<float>());
    const handpose::KdTree back(moved);
    const double reverse = handpose::rmse(data, Eigen::Isometry3d::Identity(), back);
    return std::sqrt((r.rmse * r.rmse + reverse * reverse) / 2);
  };
  const double right = fit("palm");
  CHECK(right < 0.008);  // about the sensor's noise and steps at 1.8 m
  for (const char* wrong : {"fist", "gun", "thumbs_up", "count_3"}) {
    INFO(wrong << " " << fit(wrong) << " vs " << right);
    CHECK(fit(wrong) > 2.0 * right);
  }
}

TEST_CASE("templates: downsampling, the sensor model, and bad parameters", "[synth]") {
  TemplateParams p;
  p.max_points = 300;
  const auto set = make_templates(p);
  for (const auto& t : set.templates) {
    CHECK(t.cloud.size() <= 300);
    CHECK(t.cloud.size() > 150);
  }
  TemplateParams far;
  far.distance = 5.0;
  CHECK_THROWS_WITH(make_templates(far), Contains("distance"));
  handpose::TemplateSet user;
  CHECK_THROWS_WITH(user.add(user_template("", {Eigen::Vector3f::Zero()})), Contains("name"));
  CHECK_THROWS_WITH(user.add(user_template("a", {})), Contains("no points"));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  CHECK_THROWS_WITH(user.add(user_template("a", {Eigen::Vector3f(nan, 0, 0)})),
                    Contains("non-finite"));
  user.add(user_template("a", {Eigen::Vector3f::Zero()}, TemplateKind::object));
  CHECK_THROWS_WITH(user.add(user_template("a", {Eigen::Vector3f::Zero()}, TemplateKind::object)),
                    Contains("exists"));
  CHECK(user.size() == 1);
}

TEST_CASE("voxel downsampling: one centroid per voxel, or at most N points", "[synth][cloud]") {
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 10; ++i) {
    for (int j = 0; j < 10; ++j)
      pts.emplace_back(0.001f * static_cast<float>(i), 0.001f * static_cast<float>(j), 1.0f);
  }
  pts.emplace_back(std::numeric_limits<float>::quiet_NaN(), 0.0f, 0.0f);
  // 5 mm voxels over a 9 mm square: 2 x 2 voxels of 25 points each.
  const auto v = handpose::voxel_downsample(pts, 0.005);
  REQUIRE(v.size() == 4);
  CHECK(v[0].isApprox(Eigen::Vector3f(0.002f, 0.002f, 1.0f), 1e-5f));
  const auto capped = handpose::voxel_downsample_to(pts, 30);
  CHECK(capped.size() <= 30);
  CHECK(capped.size() >= 16);
  CHECK(handpose::voxel_downsample_to(pts, 1000).size() == 100);  // finite points as they are
  CHECK_THROWS_WITH(handpose::voxel_downsample(pts, 0.0), Contains("leaf"));
  CHECK_THROWS_WITH(handpose::voxel_downsample_to(pts, 0), Contains("max_points"));
}

TEST_CASE("sequences: scripted truth, reproducible frames, label images", "[synth]") {
  for (const auto& name : sequence_names()) {
    INFO(name);
    const auto seq = make_sequence(name, {.frames = 12});
    REQUIRE(seq.size() == 12);
    std::set<std::string> gestures;
    for (const auto& f : seq.frames) {
      gestures.insert(f.truth.gesture);
      CHECK(f.truth.T_camera_hand.translation().z() == Approx(1.8).margin(0.1));
      CHECK(std::find(HandPose::names().begin(), HandPose::names().end(), f.truth.gesture) !=
            HandPose::names().end());
    }
    CHECK(gestures.size() >= (name == "rotate" ? 1u : 3u));
  }
  // Default lengths and speed.
  CHECK(make_sequence("static").size() == 180);
  CHECK(make_sequence("static", {.speed = 2.0}).size() == 90);
  CHECK(make_sequence("gestures").size() == 20 * HandPose::names().size());
  // The grasping script: approach, then touching, with the object's truth.
  const auto ball = make_sequence("ball");
  CHECK(ball.frames.front().truth.gesture == "approach_1");
  CHECK_FALSE(ball.frames.front().truth.touching);
  CHECK(ball.frames.back().truth.gesture == "grasp_ball");
  CHECK(ball.frames.back().truth.touching);
  CHECK(ball.frames.back().truth.object == "ball");
  // Lifted 15 cm by the end (camera y points down).
  CHECK(ball.frames.front().truth.T_camera_object.translation().y() -
            ball.frames.back().truth.T_camera_object.translation().y() ==
        Approx(0.15).margin(0.01));
  // A rendered frame: its hand pixels lie on the true hand, its object pixels on the ball.
  const auto& f = ball.frames[100];
  const DepthFrame frame = ball.render(100);
  const Eigen::Isometry3d hand_inv = f.truth.T_camera_hand.inverse();
  std::size_t hand = 0, object = 0, table = 0;
  for (std::size_t i = 0; i < frame.points.size(); ++i) {
    const Eigen::Vector3d p = frame.points[i].cast<double>();
    if (frame.labels[i] == Label::hand) {
      ++hand;
      CHECK((hand_inv * p).norm() < 0.16);
    } else if (frame.labels[i] == Label::object) {
      ++object;
      CHECK((p - f.truth.T_camera_object.translation()).norm() == Approx(0.045).margin(0.02));
    } else if (frame.labels[i] == Label::table) {
      ++table;
    }
  }
  CHECK(hand > 200);
  CHECK(object > 200);
  CHECK(table > 1000);
  // The same sequence and frame give the same depth image.
  const DepthFrame again = make_sequence("ball").render(100);
  CHECK(again.labels == frame.labels);
  for (std::size_t i = 0; i < frame.points.size(); i += 97) {
    if (frame.points[i].allFinite())
      CHECK(again.points[i] == frame.points[i]);
  }
  CHECK_THROWS_WITH(make_sequence("dance"), Contains("unknown sequence") && Contains("static"));
  CHECK_THROWS_WITH(make_sequence("static", {.hand_distance = 9.0}), Contains("hand_distance"));
  CHECK_THROWS_WITH(make_sequence("static", {.frames = -1}), Contains("frames"));
  CHECK_THROWS_WITH(make_sequence("static", {.speed = 0.0}), Contains("speed"));
  CHECK_THROWS(ball.render(ball.size()));
}

TEST_CASE("make_scene: wall, table, hand with forearm, object", "[synth]") {
  SceneSpec spec;
  spec.table = true;
  spec.object = "bottle";
  spec.T_camera_object = upright_view(1.6);
  spec.T_camera_object.translation() = Eigen::Vector3d(-0.15, 0.25 - 0.105, 1.6);
  const DepthFrame f = DepthCamera{}.render(make_scene(spec), 2);
  for (const Label l : {Label::wall, Label::table, Label::hand, Label::arm, Label::object}) {
    INFO(label_name(l));
    CHECK(f.indices_of(l).size() > 300);
  }
  spec.forearm = false;
  spec.hand = false;
  spec.table = false;
  spec.object.clear();
  const DepthFrame bare = DepthCamera{}.render(make_scene(spec), 2);
  CHECK(bare.indices_of(Label::wall).size() == bare.finite_count());
  spec.object = "cup";
  CHECK_THROWS_WITH(make_scene(spec), Contains("object"));
  spec.object.clear();
  spec.table = true;
  spec.wall_distance = 1.0;
  CHECK_THROWS_WITH(make_scene(spec), Contains("table"));
}

TEST_CASE("sequences of a left hand: the mirrored hand in the same script", "[synth]") {
  const auto right = make_sequence("static", {.seed = 2, .frames = 3});
  const auto left =
      make_sequence("static", {.seed = 2, .frames = 3, .handedness = handpose::Handedness::left});
  REQUIRE(left.size() == right.size());
  for (std::size_t i = 0; i < left.size(); ++i) {
    const auto& l = left.frames[i].truth;
    const auto& r = right.frames[i].truth;
    CHECK(l.handedness == handpose::Handedness::left);
    CHECK(r.handedness == handpose::Handedness::right);
    CHECK(l.gesture == r.gesture);
    CHECK(l.T_camera_hand.isApprox(r.T_camera_hand));
    // In the hand's frame the left keypoints are the right ones with x negated.
    const auto lk = l.joints.keypoints(), rk = r.joints.keypoints();
    const Eigen::Isometry3d to_hand = r.T_camera_hand.inverse();
    for (std::size_t k = 0; k < lk.size(); ++k) {
      Eigen::Vector3d m = to_hand * rk[k];
      m.x() = -m.x();
      CHECK((to_hand * lk[k] - m).norm() < 1e-9);
    }
    // And the thumb is on the other side: the depth images differ.
    CHECK(left.render(i).points.size() == right.render(i).points.size());
  }
  const auto lp = left.render(0).points, rp = right.render(0).points;
  std::size_t differ = 0;
  for (std::size_t k = 0; k < lp.size(); ++k)
    differ += lp[k].allFinite() != rp[k].allFinite() ? 1 : 0;
  CHECK(differ > 100);
}

TEST_CASE("mirrored templates: a left hand's from a right hand's, their poses rigid", "[synth]") {
  const auto& set = templates();
  const handpose::TemplateSet left = handpose::mirrored(set);
  REQUIRE(left.size() == set.size());
  const Eigen::Matrix3d M = Eigen::Vector3d(-1.0, 1.0, 1.0).asDiagonal();
  for (std::size_t i = 0; i < set.size(); ++i) {
    const handpose::Template& r = set.templates[i];
    const handpose::Template& l = left.templates[i];
    INFO(r.name);
    CHECK(l.name == r.name);
    CHECK(l.kind == r.kind);
    CHECK(l.object == r.object);
    REQUIRE(l.cloud.size() == r.cloud.size());
    CHECK(l.T_camera_model.linear().determinant() == Approx(1.0));
    CHECK(l.T_model_object.linear().determinant() == Approx(1.0));
    // Placed where it was seen, each point is the original's mirrored across the camera's
    // y-z plane; the held object's pose is mirrored alike.
    for (std::size_t k = 0; k < r.cloud.size(); k += 97) {
      const Eigen::Vector3d want = M * (r.T_camera_model * r.cloud[k].cast<double>());
      CHECK((l.T_camera_model * l.cloud[k].cast<double>() - want).norm() < 1e-6);
    }
    const Eigen::Vector3d o = (l.T_camera_model * l.T_model_object).translation();
    CHECK((o - M * (r.T_camera_model * r.T_model_object).translation()).norm() < 1e-9);
  }
  // Twice mirrored is the set again.
  const handpose::TemplateSet back = handpose::mirrored(left);
  for (std::size_t i = 0; i < set.size(); ++i) {
    CHECK(back.templates[i].cloud == set.templates[i].cloud);
    CHECK(back.templates[i].T_camera_model.isApprox(set.templates[i].T_camera_model));
  }
}

TEST_CASE("templates of a left hand: the side the camera sees, which a mirrored one does not",
          "[synth]") {
  TemplateParams lp;
  lp.handedness = handpose::Handedness::left;
  const handpose::TemplateSet left = make_templates(lp);
  const handpose::TemplateSet mirror = handpose::mirrored(templates());
  REQUIRE(left.size() == mirror.size());
  for (std::size_t i = 0; i < left.size(); ++i) {
    CHECK(left.templates[i].name == mirror.templates[i].name);
    CHECK(left.templates[i].kind == mirror.templates[i].kind);
  }
  // A noisy Kinect view of a left hand, in its own frame, against a template in the same
  // frame: the RMSE both ways (points of each to the other's nearest).
  TemplateParams noisy = lp;
  noisy.noisy = true;
  noisy.seed = 3;
  const handpose::TemplateSet views = make_templates(noisy);
  const auto apart = [](const std::vector<Eigen::Vector3f>& a,
                        const std::vector<Eigen::Vector3f>& b) {
    const handpose::KdTree ta(a), tb(b);
    const double ab = handpose::rmse(a, Eigen::Isometry3d::Identity(), tb);
    const double ba = handpose::rmse(b, Eigen::Isometry3d::Identity(), ta);
    return std::sqrt((ab * ab + ba * ba) / 2);
  };
  // Seen palm-on (the canonical view) a mirrored template is the left hand's own.
  const auto& palm = views.at("palm").cloud;
  INFO("palm: left " << apart(palm, left.at("palm").cloud) << " mirrored "
                     << apart(palm, mirror.at("palm").cloud));
  CHECK(apart(palm, mirror.at("palm").cloud) < 1.2 * apart(palm, left.at("palm").cloud));
  // Seen from the grasp view, turned to show the back of the hand, the mirrored template shows
  // the back from the other side.
  for (const char* name : {"approach_1", "grasp_ball"}) {
    const auto& view = views.at(name).cloud;
    const double own = apart(view, left.at(name).cloud);
    const double mirrored = apart(view, mirror.at(name).cloud);
    INFO(name << ": left " << own << " mirrored " << mirrored);
    CHECK(own < 0.006);
    CHECK(mirrored > 2.0 * own);
  }
}
