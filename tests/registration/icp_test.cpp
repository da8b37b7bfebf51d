// SPDX-License-Identifier: BSD-3-Clause
#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>
#include <numbers>
#include <vector>

#include <Eigen/Geometry>
#include <handpose/registration.hpp>
#include <support/catch.hpp>
#include <support/clouds.hpp>
#include <support/data.hpp>
#include <support/pcd.hpp>
#include <support/registration_data.hpp>

using handpose::icp;
using handpose::IcpParams;
using handpose::KdTree;
using handpose::Status;
namespace ht = handpose::test;
using ht::hand_pair;
using ht::plain_icp;
using ht::SurfacePair;

namespace {

constexpr double deg = std::numbers::pi / 180.0;

}  // namespace

TEST_CASE("icp matches a plain nearest-neighbour + Kabsch loop iteration for iteration", "[icp]") {
  const auto seed = GENERATE(1u, 2u, 3u);
  const SurfacePair s = hand_pair(seed, 10 * deg, 0.02);
  const KdTree tree(s.data);
  for (const int iterations : {1, 5, 30}) {
    const auto r = icp(s.model, tree, {.max_iterations = iterations, .tolerance = 0.0});
    REQUIRE(r.ok());
    CHECK(r.iterations == iterations);
    CHECK_FALSE(r.converged);
    const auto e = ht::pose_error(r.T_target_source, plain_icp(s.model, tree, iterations));
    CHECK(e.rotation_deg < 1e-4);
    CHECK(e.translation_m < 1e-7);
  }
}

TEST_CASE("icp converges from 20 deg / 5 cm on a smooth hand-sized surface", "[icp]") {
  const auto seed = GENERATE(1u, 2u, 3u, 4u, 5u);
  const SurfacePair s = hand_pair(seed, 20 * deg, 0.05);
  const KdTree tree(s.data);
  const auto r = icp(s.model, tree, {.max_iterations = 1000});
  REQUIRE(r.ok());
  CHECK(r.converged);
  // Two noisy samplings of a smooth surface: the error surface is flat along the surface and
  // its minima sit a few tenths of a degree from the truth (ICP started at the truth lands
  // 0.17 to 0.43 deg away on these seeds).
  const auto e = ht::pose_error_at(r.T_target_source, s.truth, ht::centroid(s.model));
  CHECK(e.rotation_deg < 1.0);
  CHECK(e.translation_m < 0.001);
  CHECK(r.fitness == 1.0);
  CHECK(r.rmse < 0.002);  // about sqrt(2) x 1 mm of noise
}

TEST_CASE("icp defaults stop only where 30 fixed iterations end up", "[icp]") {
  const auto seed = GENERATE(1u, 2u, 3u, 4u, 5u, 6u);
  const SurfacePair s = hand_pair(seed, 10 * deg, 0.02);
  const KdTree tree(s.data);
  const auto fixed = icp(s.model, tree, {.max_iterations = 30, .tolerance = 0.0});
  const auto defaults = icp(s.model, tree);
  REQUIRE(defaults.ok());
  const auto e = ht::pose_error(defaults.T_target_source, fixed.T_target_source);
  CHECK(e.rotation_deg < 0.01);
  CHECK(e.translation_m < 1e-4);
}

TEST_CASE("a converged flag can be trusted: more iterations do not move the pose", "[icp]") {
  const auto seed = GENERATE(7u, 8u, 9u, 10u);
  const SurfacePair s = hand_pair(seed, 15 * deg, 0.03);
  const KdTree tree(s.data);
  const auto r = icp(s.model, tree, {.max_iterations = 300});
  REQUIRE(r.converged);
  CHECK(r.iterations < 300);
  const auto more = icp(s.model, tree, {.max_iterations = 300, .tolerance = 0.0});
  const Eigen::Vector3d c = ht::centroid(s.model);
  // Within a few motion tolerances (1e-5 m) for any model point.
  const auto e = ht::pose_error_at(r.T_target_source, more.T_target_source, c);
  CHECK(e.translation_m < 5e-5);
  CHECK(e.rotation_deg < 0.01);
}

TEST_CASE("icp from the identity pose converges at once", "[icp]") {
  const auto s = hand_pair(3, 0.0, 0.0);
  const auto same = s.model;  // data = model exactly
  const KdTree tree(same);
  const auto r = icp(s.model, tree);
  REQUIRE(r.ok());
  CHECK(r.converged);
  CHECK(r.iterations <= 1);
  CHECK(r.rmse < 1e-7);  // the correspondence grid holds points in float
  CHECK((r.T_target_source.matrix() - Eigen::Matrix4d::Identity()).norm() < 1e-6);
}

TEST_CASE("icp composes with the initial guess", "[icp]") {
  const auto s = hand_pair(4, 0.0, 0.0);
  handpose::Rng rng(4);
  const Eigen::Isometry3d far = ht::random_rigid(rng, 2.0);  // data far away and turned
  const auto data = ht::transformed(s.data, far);
  const KdTree tree(data);
  const Eigen::Isometry3d near_guess = ht::perturbation(rng, 5 * deg, 0.01) * far;
  const auto r = icp(s.model, tree, {.max_iterations = 1000}, near_guess);
  REQUIRE(r.ok());
  CHECK(r.converged);
  const auto e = ht::pose_error_at(r.T_target_source, far, ht::centroid(s.model));
  CHECK(e.rotation_deg < 1.0);
  CHECK(e.translation_m < 1e-3);
}

TEST_CASE("icp results do not depend on the thread count", "[icp][determinism][threads]") {
  // Models of 2,048 points and more are split across threads (smaller ones run on the
  // calling thread): a hand-sized one and a large one.
  for (const std::size_t points : {std::size_t{3000}, std::size_t{20000}}) {
    const SurfacePair s = hand_pair(5, 10 * deg, 0.02, points, 40000);
    const KdTree tree(s.data);
    const auto one = icp(s.model, tree, {.num_threads = 1});
    for (const int threads : {2, 3, 0}) {
      const auto many = icp(s.model, tree, {.num_threads = threads});
      CHECK(many.T_target_source.matrix() == one.T_target_source.matrix());
      CHECK(many.rmse == one.rmse);
      CHECK(many.iterations == one.iterations);
    }
  }
}

TEST_CASE("icp's memory kept between calls carries no state from one call to the next",
          "[icp][determinism]") {
  // The search grid and the model copy are recycled across calls on a thread: a call after a
  // larger and a smaller problem must give the bits of the first call.
  const SurfacePair a = hand_pair(6, 10 * deg, 0.02);
  const SurfacePair big = hand_pair(7, 20 * deg, 0.03, 6000, 40000);
  const SurfacePair small = hand_pair(8, 5 * deg, 0.01, 300, 900);
  const KdTree tree_a(a.data);
  const auto first = icp(a.model, tree_a);
  REQUIRE(first.ok());
  for (const SurfacePair* other : {&big, &small}) {
    const KdTree tree(other->data);
    REQUIRE(icp(other->model, tree).ok());
    const auto again = icp(a.model, tree_a);
    CHECK(again.T_target_source.matrix() == first.T_target_source.matrix());
    CHECK(again.rmse == first.rmse);
    CHECK(again.iterations == first.iterations);
  }
}

TEST_CASE("max correspondence distance and trimming handle partial overlap", "[icp]") {
  // The data shows only half of the model's surface plus a distant clutter blob.
  const SurfacePair s = hand_pair(6, 8 * deg, 0.01);
  std::vector<Eigen::Vector3f> partial;
  const Eigen::Isometry3d inv = s.truth.inverse();
  for (const auto& p : s.data) {
    if ((inv * p.cast<double>()).x() > 0.0)
      partial.push_back(p);
  }
  handpose::Rng rng(6);
  for (int i = 0; i < 3000; ++i) {
    partial.push_back((s.truth * Eigen::Vector3d(-0.07, 0.0, 0.08) + ht::gaussian_vector(rng, 0.01))
                          .cast<float>());
  }
  const KdTree tree(partial);
  const Eigen::Vector3d c = ht::centroid(s.model);
  const auto plain = icp(s.model, tree, {.max_iterations = 400});
  const auto bounded =
      icp(s.model, tree, {.max_iterations = 400, .max_correspondence_distance = 0.005});
  const auto trimmed = icp(s.model, tree, {.max_iterations = 400, .trim_fraction = 0.5});
  const auto e_plain = ht::pose_error_at(plain.T_target_source, s.truth, c);
  const auto e_bounded = ht::pose_error_at(bounded.T_target_source, s.truth, c);
  const auto e_trimmed = ht::pose_error_at(trimmed.T_target_source, s.truth, c);
  // Half of a smooth patch lets the model slide a little; the plain run is dragged 2.7 cm.
  CHECK(e_plain.translation_m > 0.02);
  CHECK(e_plain.rotation_deg > 15.0);
  CHECK(e_bounded.translation_m < 0.006);
  CHECK(e_bounded.rotation_deg < 3.0);
  CHECK(e_trimmed.translation_m < 0.004);
  CHECK(e_trimmed.rotation_deg < 3.0);
  CHECK(bounded.fitness == Approx(0.5).margin(0.06));
  CHECK(plain.fitness == 1.0);
}

TEST_CASE("icp reproduces PCL's bunny regression (bun0 -> bun4)", "[icp][real]") {
  const auto source = ht::read_pcd(ht::real_data("pcl_test/bun0.pcd"));
  const auto target = ht::read_pcd(ht::real_data("pcl_test/bun4.pcd"));
  REQUIRE(source.points.size() == 397);
  REQUIRE(target.points.size() == 361);
  const KdTree tree(target.points);
  const auto r = icp(source.points, tree,
                     {.max_iterations = 50, .tolerance = 0.0, .max_correspondence_distance = 0.05});
  REQUIRE(r.ok());
  Eigen::Matrix4d expected;
  expected << 0.8806, 0.0365, -0.4724, 0.03453, -0.02354, 0.9992, 0.03326, -0.001519, 0.4732,
      -0.01817, 0.8808, 0.04116, 0, 0, 0, 1;
  const Eigen::Matrix4d got = r.T_target_source.matrix();
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      const double tol = (i == 0 && j == 1) ? 1e-2 : 1e-3;  // PCL's own tolerances
      INFO("element " << i << "," << j << ": " << got(i, j) << " vs " << expected(i, j));
      CHECK(std::abs(got(i, j) - expected(i, j)) < tol);
    }
  }
}

TEST_CASE("icp bad input gives a clear status and loses nothing", "[icp][edge]") {
  const auto s = hand_pair(7, 5 * deg, 0.01, 300, 1000);
  const KdTree tree(s.data);
  Eigen::Isometry3d initial = Eigen::Isometry3d::Identity();
  initial.translation() << 0.01, 0.0, 0.0;
  SECTION("empty model") {
    const std::vector<Eigen::Vector3f> none;
    const auto r = icp(none, tree, {}, initial);
    CHECK(r.status == Status::too_few_points);
    CHECK(r.T_target_source.matrix() == initial.matrix());
  }
  SECTION("empty data") {
    const std::vector<Eigen::Vector3f> none;
    const KdTree empty(none);
    const auto r = icp(s.model, empty, {}, initial);
    CHECK(r.status == Status::too_few_points);
    CHECK(r.T_target_source.matrix() == initial.matrix());
  }
  SECTION("NaN model points are skipped and counted") {
    auto model = s.model;
    for (std::size_t i = 0; i < model.size(); i += 10)
      model[i].setConstant(std::nanf(""));
    const auto r = icp(model, tree);
    REQUIRE(r.ok());
    CHECK(r.skipped_nonfinite == 30);
    CHECK(r.fitness == 1.0);
  }
  SECTION("all-NaN model") {
    const std::vector<Eigen::Vector3f> nan(10, Eigen::Vector3f::Constant(std::nanf("")));
    CHECK(icp(nan, tree).status == Status::too_few_points);
  }
  SECTION("a collinear model is degenerate, and the pose is kept") {
    std::vector<Eigen::Vector3f> line;
    for (int i = 0; i < 50; ++i)
      line.emplace_back(0.002f * static_cast<float>(i), 0.0f, 0.0f);
    const auto r = icp(line, tree, {}, initial);
    CHECK(r.status == Status::degenerate);
    CHECK(r.T_target_source.matrix() == initial.matrix());
  }
  SECTION("nothing within the max correspondence distance") {
    Eigen::Isometry3d away = Eigen::Isometry3d::Identity();
    away.translation() << 5.0, 0.0, 0.0;
    const auto r = icp(s.model, tree, {.max_correspondence_distance = 0.01}, away);
    CHECK(r.status == Status::too_few_points);
    CHECK(r.fitness == 0.0);
    CHECK(r.T_target_source.matrix() == away.matrix());
  }
  SECTION("zero iterations only scores the initial pose") {
    const auto r = icp(s.model, tree, {.max_iterations = 0}, initial);
    REQUIRE(r.ok());
    CHECK(r.iterations == 0);
    CHECK(r.T_target_source.matrix() == initial.matrix());
    CHECK(r.rmse == Approx(handpose::rmse(s.model, initial, tree)).epsilon(1e-5));
  }
  SECTION("parameters out of their domain throw, naming the field") {
    CHECK_THROWS_WITH(icp(s.model, tree, {.max_iterations = -1}), Contains("max_iterations"));
    CHECK_THROWS_WITH(icp(s.model, tree, {.tolerance = -1.0}), Contains("tolerance"));
    CHECK_THROWS_WITH(icp(s.model, tree, {.max_correspondence_distance = 0.0}),
                      Contains("max_correspondence_distance"));
    CHECK_THROWS_WITH(icp(s.model, tree, {.trim_fraction = 1.0}), Contains("trim_fraction"));
    CHECK_THROWS_WITH(icp(s.model, tree, {.num_threads = -2}), Contains("num_threads"));
  }
}

TEST_CASE("rmse and model probabilities follow the paper", "[icp]") {
  const auto s = hand_pair(8, 10 * deg, 0.02, 500, 3000);
  const KdTree tree(s.data);
  const auto r = icp(s.model, tree, {.max_iterations = 50});
  REQUIRE(r.ok());
  CHECK(handpose::rmse(s.model, r.T_target_source, tree) == Approx(r.rmse).epsilon(1e-5));
  const std::vector<Eigen::Vector3f> none;
  CHECK(std::isinf(handpose::rmse(none, r.T_target_source, tree)));

  const std::vector<double> e = {0.005, 0.010, 0.020};
  const auto p = handpose::model_probabilities(e);
  CHECK(p[0] == Approx(4.0 / 7.0));
  CHECK(p[1] == Approx(2.0 / 7.0));
  CHECK(p[2] == Approx(1.0 / 7.0));
  const std::vector<double> with_inf = {0.01, std::numeric_limits<double>::infinity()};
  CHECK(handpose::model_probabilities(with_inf) == std::vector<double>{1.0, 0.0});
  const std::vector<double> with_zero = {0.0, 0.01, 0.0};
  CHECK(handpose::model_probabilities(with_zero) == std::vector<double>{0.5, 0.0, 0.5});
  const std::vector<double> all_inf(2, std::numeric_limits<double>::infinity());
  CHECK(handpose::model_probabilities(all_inf) == std::vector<double>{0.0, 0.0});
  CHECK(handpose::model_probabilities({}).empty());
  const std::vector<double> bad = {0.01, -1.0};
  CHECK_THROWS_AS(handpose::model_probabilities(bad), std::invalid_argument);
}

TEST_CASE("IcpTarget::any_within agrees with brute force, near the data and far from it", "[icp]") {
  // Near queries are answered by the grid, far ones (the ball too wide for it) by the kd-tree.
  const SurfacePair s = hand_pair(3, 10 * deg, 0.02, 500, 5000);
  const KdTree tree(s.data);
  const handpose::IcpTarget engine(tree);
  handpose::Rng rng(11);
  std::size_t near = 0, far = 0;
  for (int q = 0; q < 2000; ++q) {
    const Eigen::Vector3d base = s.data[rng.below(s.data.size())].cast<double>();
    const double spread = q % 2 == 0 ? 0.01 : 0.3;
    const Eigen::Vector3d p =
        base + spread * Eigen::Vector3d(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5);
    const double r = q % 3 == 0 ? 0.002 : (q % 3 == 1 ? 0.02 : 0.2);
    double best = std::numeric_limits<double>::infinity();
    for (const auto& d : s.data)
      best = std::min(best, (d.cast<double>() - p).norm());
    if (std::abs(best - r) < 1e-5)
      continue;  // within float rounding of the radius: either answer is right
    (best <= r ? near : far) += 1;
    REQUIRE(engine.any_within(p, r) == (best <= r));
  }
  CHECK(near > 100);
  CHECK(far > 100);
}

TEST_CASE("IcpTarget: a prepared target and model give icp()'s result, and reused memory "
          "changes nothing", "[icp]") {
  const SurfacePair s = hand_pair(5, 12 * deg, 0.02, 800, 6000);
  const SurfacePair other = hand_pair(6, 8 * deg, 0.01, 300, 2000);
  const KdTree tree(s.data);
  const KdTree other_tree(other.data);
  const handpose::IcpParams params{.max_iterations = 40, .max_correspondence_distance = 0.05};
  const auto plain = handpose::icp(s.model, tree, params);
  REQUIRE(plain.ok());
  // The same through a target and a model made once.
  const handpose::IcpTarget target(tree);
  const auto model = handpose::IcpModel::from(s.model);
  handpose::IcpWorkspace ws;
  const auto prepared = handpose::icp(model, target, params, Eigen::Isometry3d::Identity(), ws);
  CHECK(prepared.T_target_source.isApprox(plain.T_target_source, 0.0));
  CHECK(prepared.rmse == plain.rmse);
  CHECK(prepared.iterations == plain.iterations);
  // A scratch that served another (smaller) cloud first: its grid memory is reused.
  handpose::IcpScratch scratch;
  (void)handpose::icp(other.model, other_tree, params, Eigen::Isometry3d::Identity(), scratch);
  const auto reused = handpose::icp(s.model, tree, params, Eigen::Isometry3d::Identity(), scratch);
  CHECK(reused.T_target_source.isApprox(plain.T_target_source, 0.0));
  CHECK(reused.rmse == plain.rmse);
  // A target built into a released target's memory.
  handpose::IcpTarget first(other_tree);
  const handpose::IcpTarget second(tree, std::move(first).release());
  const auto again = handpose::icp(model, second, params, Eigen::Isometry3d::Identity(), ws);
  CHECK(again.T_target_source.isApprox(plain.T_target_source, 0.0));
  CHECK(again.fitness == plain.fitness);
  // The stochastic search over a prepared target equals the one over the tree.
  const handpose::StochasticIcpParams sp{.restarts = 8, .seed = 3};
  const auto by_tree = handpose::stochastic_icp(s.model, tree, sp);
  const auto by_target = handpose::stochastic_icp(model, target, sp);
  CHECK(by_target.T_target_source.isApprox(by_tree.T_target_source, 0.0));
  CHECK(by_target.best_restart == by_tree.best_restart);
  const auto by_scratch = handpose::stochastic_icp(s.model, tree, sp, scratch);
  CHECK(by_scratch.T_target_source.isApprox(by_tree.T_target_source, 0.0));
  const auto around_tree = handpose::stochastic_icp(s.model, tree, sp, plain.T_target_source);
  const auto around_scratch =
      handpose::stochastic_icp(s.model, tree, sp, plain.T_target_source, scratch);
  CHECK(around_scratch.T_target_source.isApprox(around_tree.T_target_source, 0.0));
  // Parameters are still checked.
  CHECK_THROWS_AS(handpose::icp(model, target, {.max_iterations = -1},
                                Eigen::Isometry3d::Identity(), ws),
                  std::invalid_argument);
}
