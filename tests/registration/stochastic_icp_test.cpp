// SPDX-License-Identifier: BSD-3-Clause
#include <cmath>
#include <numbers>
#include <vector>

#include <Eigen/Geometry>
#include <handpose/registration.hpp>
#include <support/catch.hpp>
#include <support/clouds.hpp>
#include <support/registration_data.hpp>

using handpose::KdTree;
using handpose::Status;
using handpose::StochasticIcpParams;
namespace ht = handpose::test;

namespace {

constexpr double deg = std::numbers::pi / 180.0;

using Trial = ht::SurfacePair;

// The data is the model's surface turned by `angle` about its centroid and moved by 5 cm.
Trial trial(std::uint64_t seed, double angle, std::size_t n_model = 3000,
            std::size_t n_data = 15000) {
  return ht::rotated_pair(seed, angle, n_model, n_data);
}

bool recovered(const handpose::IcpResult& r, const Trial& t) {
  const auto e = ht::pose_error_at(r.T_target_source, t.truth, ht::centroid(t.model));
  return r.ok() && e.rotation_deg < 2.0 && e.translation_m < 0.005;
}

}  // namespace

TEST_CASE("stochastic ICP succeeds where plain ICP fails from a large rotation", "[stochastic]") {
  const auto seed = GENERATE(1u, 2u, 3u);
  const Trial t = trial(seed, 150 * deg);
  const KdTree tree(t.data);
  // Plain ICP from the centroids aligned, no rotation: a local minimum.
  Eigen::Isometry3d centred = Eigen::Isometry3d::Identity();
  centred.translation() = ht::centroid(t.data) - ht::centroid(t.model);
  const auto plain = handpose::icp(t.model, tree, {.max_iterations = 100}, centred);
  CHECK_FALSE(recovered(plain, t));
  const auto stochastic = handpose::stochastic_icp(t.model, tree, {.seed = seed});
  CHECK(recovered(stochastic, t));
  CHECK(stochastic.best_restart >= 0);
  CHECK(stochastic.rmse < plain.rmse);
}

// Issue #2's bar: at least 95 of 100 trials with rotations uniform up to 90 degrees. About 20 s
// in Release; the sanitizer runs leave [slow] out.
TEST_CASE("stochastic ICP recovers rotations up to 90 degrees", "[stochastic][slow]") {
  int ok = 0;
  const int trials = 100;
  for (int i = 0; i < trials; ++i) {
    handpose::Rng rng(500 + static_cast<std::uint64_t>(i));
    const double angle = rng.unit() * 90 * deg;
    const Trial t = trial(100 + static_cast<std::uint64_t>(i), angle);
    const KdTree tree(t.data);
    if (recovered(handpose::stochastic_icp(t.model, tree, {.seed = 1}), t))
      ++ok;
  }
  CHECK(ok >= 95);
}

TEST_CASE("stochastic ICP is deterministic across seeds and thread counts",
          "[stochastic][determinism][threads]") {
  const Trial t = trial(4, 60 * deg);
  const KdTree tree(t.data);
  const auto a = handpose::stochastic_icp(t.model, tree, {.seed = 9});
  const auto b = handpose::stochastic_icp(t.model, tree, {.seed = 9});
  CHECK(a.T_target_source.matrix() == b.T_target_source.matrix());
  for (const int threads : {2, 3, 0}) {
    const auto c = handpose::stochastic_icp(t.model, tree, {.seed = 9, .num_threads = threads});
    CHECK(c.T_target_source.matrix() == a.T_target_source.matrix());
    CHECK(c.best_restart == a.best_restart);
    CHECK(c.rmse == a.rmse);
  }
  CHECK(recovered(a, t));
  // Another seed draws other restarts and still finds the pose; a single restart shows the
  // draw itself differs.
  CHECK(recovered(handpose::stochastic_icp(t.model, tree, {.seed = 10}), t));
  const auto one9 = handpose::stochastic_icp(t.model, tree, {.restarts = 1, .seed = 9});
  const auto one10 = handpose::stochastic_icp(t.model, tree, {.restarts = 1, .seed = 10});
  CHECK(one9.T_target_source.matrix() != one10.T_target_source.matrix());
}

TEST_CASE("stochastic ICP with screening keeps determinism and finds the pose",
          "[stochastic][determinism][threads]") {
  const Trial t = trial(8, 45 * deg);
  const KdTree tree(t.data);
  const StochasticIcpParams p{.seed = 3, .keep_restarts = 15, .screen_iterations = 3};
  const auto one = handpose::stochastic_icp(t.model, tree, p);
  auto p2 = p;
  p2.num_threads = 2;
  const auto two = handpose::stochastic_icp(t.model, tree, p2);
  CHECK(one.T_target_source.matrix() == two.T_target_source.matrix());
  CHECK(recovered(one, t));
  CHECK_THROWS_WITH(handpose::stochastic_icp(t.model, tree, {.keep_restarts = -1}),
                    Contains("keep_restarts"));
  CHECK_THROWS_WITH(handpose::stochastic_icp(t.model, tree, {.screen_iterations = 0}),
                    Contains("screen_iterations"));
}

TEST_CASE("stochastic ICP around a prior re-initialises a nearby pose", "[stochastic]") {
  const Trial t = trial(5, 120 * deg);
  const KdTree tree(t.data);
  handpose::Rng rng(5);
  const Eigen::Isometry3d prior = ht::perturbation(rng, 25 * deg, 0.02) * t.truth;
  const auto r = handpose::stochastic_icp(
      t.model, tree, {.restarts = 10, .translation_sigma = 0.01, .max_rotation = 30 * deg}, prior);
  CHECK(recovered(r, t));
}

TEST_CASE("stochastic ICP without subsampling is the paper's algorithm", "[stochastic]") {
  const Trial t = trial(6, 70 * deg);
  const KdTree tree(t.data);
  const auto r = handpose::stochastic_icp(t.model, tree, {.restart_model_points = 0});
  CHECK(recovered(r, t));
}

TEST_CASE("stochastic ICP bad input", "[stochastic][edge]") {
  const Trial t = trial(7, 10 * deg, 200, 500);
  const KdTree tree(t.data);
  const std::vector<Eigen::Vector3f> none;
  CHECK(handpose::stochastic_icp(none, tree).status == Status::too_few_points);
  const KdTree empty(none);
  CHECK(handpose::stochastic_icp(t.model, empty).status == Status::too_few_points);
  CHECK_THROWS_WITH(handpose::stochastic_icp(t.model, tree, {.restarts = 0}), Contains("restarts"));
  CHECK_THROWS_WITH(handpose::stochastic_icp(t.model, tree, {.translation_sigma = -1.0}),
                    Contains("translation_sigma"));
  CHECK_THROWS_WITH(handpose::stochastic_icp(t.model, tree, {.num_threads = -1}),
                    Contains("num_threads"));
  CHECK_THROWS_WITH(handpose::stochastic_icp(t.model, tree, {.max_correspondence_distance = -1.0}),
                    Contains("max_correspondence_distance"));
}

TEST_CASE("a batch of stochastic ICP searches gives each model its own search's result",
          "[stochastic][determinism][threads]") {
  const Trial t = trial(11, 60 * deg, 1200, 6000);
  const KdTree tree(t.data);
  const handpose::IcpTarget target(tree);
  // Three models on one target, each with its own parameters: the whole model, every other
  // point under screening, and a model too small to search (it fails alone, not the batch).
  const auto whole = handpose::IcpModel::from(t.model);
  const auto half = whole.every(2);
  const auto tiny =
      handpose::IcpModel::from(std::vector<Eigen::Vector3f>(t.model.begin(), t.model.begin() + 2));
  const std::vector<const handpose::IcpModel*> models{&whole, &half, &tiny};
  const std::vector<StochasticIcpParams> params{
      {.restarts = 20, .seed = 4},
      {.restarts = 20, .seed = 5, .keep_restarts = 6, .screen_iterations = 3},
      {.restarts = 20, .seed = 6}};
  for (const int threads : {1, 2}) {
    const auto batch = handpose::detail::stochastic_icp_each(
        std::span<const handpose::IcpModel* const>(models), target,
        std::span<const StochasticIcpParams>(params), nullptr, threads);
    REQUIRE(batch.size() == 3);
    for (std::size_t i = 0; i < models.size(); ++i) {
      const auto alone = handpose::stochastic_icp(*models[i], target, params[i]);
      CHECK(batch[i].status == alone.status);
      CHECK(batch[i].T_target_source.matrix() == alone.T_target_source.matrix());
      CHECK(batch[i].best_restart == alone.best_restart);
      CHECK((batch[i].rmse == alone.rmse || (!batch[i].ok() && !alone.ok())));
    }
    CHECK(recovered(batch[0], t));
    CHECK(batch[2].status == Status::too_few_points);
  }
  CHECK_THROWS_WITH(handpose::detail::stochastic_icp_each(
                        std::span<const handpose::IcpModel* const>(models), target,
                        std::span<const StochasticIcpParams>(params).first(2), nullptr, 1),
                    Contains("one StochasticIcpParams per model"));
}
