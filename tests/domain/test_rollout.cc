#include <cmath>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>

#include "boptgmm/domain/demonstration.h"
#include "boptgmm/domain/em.h"
#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/gmm.h"
#include "boptgmm/domain/gmr.h"
#include "boptgmm/domain/random.h"
#include "boptgmm/domain/rollout.h"
#include "boptgmm/domain/stability.h"

namespace boptgmm {
namespace {

using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

// One component with ṡ = rate · (s − attractor): Σ_s = I, Σ_ṡs = rate·I,
// Σ_ṡ = (rate² + 1) I.
Gmm LinearSystem(const Eigen::Vector3d& attractor, double rate) {
  Eigen::MatrixXd sigma = Eigen::MatrixXd::Identity(6, 6);
  sigma.bottomLeftCorner(3, 3) = rate * Eigen::Matrix3d::Identity();
  sigma.topRightCorner(3, 3) = rate * Eigen::Matrix3d::Identity();
  sigma.bottomRightCorner(3, 3) *= rate * rate + 1.0;
  Eigen::VectorXd mean(6);
  mean << attractor, Eigen::Vector3d::Zero();
  return Gmm(Eigen::VectorXd::Ones(1), {mean}, {sigma}, 3);
}

// Ten noisy exponential approaches to `attractor` recorded at 30 Hz for 4 s:
// starts around attractor + (0.10, 0.05, 0.10) m, time constants 0.5–0.7 s,
// white position noise of 0.2 mm.
std::vector<Demonstration> ConvergingDemos(const Eigen::Vector3d& attractor, RandomEngine& rng) {
  constexpr int kSamples = 121;
  constexpr double kRateHz = 30.0;
  std::vector<Demonstration> demos;
  for (int demo = 0; demo < 10; ++demo) {
    Eigen::Vector3d offset(0.10, 0.05, 0.10);
    for (int i = 0; i < 3; ++i) offset(i) += 0.04 * UniformUnit(rng) - 0.02;
    const double time_constant = 0.5 + 0.2 * UniformUnit(rng);
    Demonstration d;
    d.times.resize(kSamples);
    d.positions.resize(kSamples, 3);
    for (int t = 0; t < kSamples; ++t) {
      d.times(t) = t / kRateHz;
      const Eigen::Vector3d p = attractor + offset * std::exp(-d.times(t) / time_constant);
      for (int i = 0; i < 3; ++i) d.positions(t, i) = p(i) + 2e-4 * StandardNormal(rng);
    }
    demos.push_back(std::move(d));
  }
  return demos;
}

}  // namespace

TEST_CASE("A policy fitted to converging demos reaches their attractor",
          "[domain][rollout][em]") {
  const Eigen::Vector3d attractor(0.30, -0.05, 0.20);
  RandomEngine data_rng(20240612);
  const std::vector<Demonstration> demos = ConvergingDemos(attractor, data_rng);
  const Eigen::MatrixXd rows =
      BuildTrainingRows(demos, {.velocity_estimate = VelocityEstimate::kCentralDifference});
  REQUIRE(rows.rows() == 10 * 121);
  RandomEngine fit_rng(7);
  const EmResult fit = FitGmm(rows, 3, {.num_components = 5, .n_init = 2}, fit_rng);
  const GmrPolicy policy(fit.gmm);
  INFO(fit.summary.Report());
  INFO(AnalyzeStability(policy).Report());

  // Central differences: backward ones correlate the noise of s and ṡ
  // (+σ²/dt), which biases A towards positive where s varies little, i.e. at
  // the attractor, and shifts the fitted equilibrium by several mm.
  // Start near each demo's first sample (within 5 mm) and integrate 8 s at 1 kHz.
  // Measured: final distances 0.6–1.9 mm.
  RandomEngine start_rng(99);
  double worst_distance = 0.0;
  for (const Demonstration& demo : demos) {
    Eigen::Vector3d start = demo.positions.row(0).transpose();
    for (int i = 0; i < 3; ++i) start(i) += 0.01 * UniformUnit(start_rng) - 0.005;
    const RolloutResult result = Rollout(policy, start, {.dt = 1e-3, .steps = 8000});
    REQUIRE_FALSE(result.diverged);
    const Eigen::Vector3d final_state = result.states.bottomRows(1).transpose();
    worst_distance = std::max(worst_distance, (final_state - attractor).norm());
    // Nearly at rest (the demos start at about 0.25 m/s).
    CHECK(result.final_speed < 1e-3);
  }
  INFO("worst final distance to the attractor " << worst_distance << " m");
  CHECK(worst_distance < 3e-3);
}

TEST_CASE("Euler rollout of a linear system matches the closed form", "[domain][rollout]") {
  const Eigen::Vector3d attractor(0.1, -0.2, 0.3);
  const GmrPolicy policy(LinearSystem(attractor, -2.0));
  const Eigen::Vector3d start(0.5, 0.5, 0.5);
  const RolloutResult result = Rollout(policy, start, {.dt = 1e-3, .steps = 1000});
  REQUIRE(result.steps_run == 1000);
  REQUIRE(result.states.rows() == 1001);
  REQUIRE(result.states.cols() == 3);
  CHECK(result.states.row(0) == start.transpose());
  CHECK_FALSE(result.diverged);
  // e_n = (1 − 2 dt)^n e_0.
  const double factor = std::pow(1.0 - 2e-3, 1000);
  for (int i = 0; i < 3; ++i) {
    CHECK_THAT(result.states(1000, i) - attractor(i),
               WithinRel((start(i) - attractor(i)) * factor, 1e-11));
  }
  const double final_distance = (result.states.row(1000).transpose() - attractor).norm();
  CHECK_THAT(result.final_speed, WithinRel(2.0 * final_distance, 1e-9));
}

TEST_CASE("Rollout stops early once the speed is below stop_speed", "[domain][rollout]") {
  const Eigen::Vector3d attractor = Eigen::Vector3d::Zero();
  const GmrPolicy policy(LinearSystem(attractor, -1.0));
  const Eigen::Vector3d start(0.1, 0.0, 0.0);
  const RolloutResult result =
      Rollout(policy, start, {.dt = 1e-3, .steps = 100000, .stop_speed = 1e-3});
  // |ṡ| = |s| = 0.1 (1 − dt)^n < 1e-3 first at n = ceil(ln(1e-2) / ln(0.999)).
  const int expected = static_cast<int>(std::ceil(std::log(1e-2) / std::log(1.0 - 1e-3)));
  CHECK(result.steps_run == expected);
  CHECK(result.states.rows() == expected + 1);
  CHECK(result.final_speed < 1e-3);
  CHECK(result.final_speed > 0.999e-3 * (1.0 - 1e-3));
}

TEST_CASE("An unstable policy is reported as diverged, not as an error", "[domain][rollout]") {
  const GmrPolicy policy(LinearSystem(Eigen::Vector3d::Zero(), 1.0));
  // Doubling every step leaves double range after about 1024 steps.
  const RolloutResult result =
      Rollout(policy, Eigen::Vector3d(1.0, 1.0, 1.0), {.dt = 1.0, .steps = 5000});
  CHECK(result.diverged);
  CHECK(result.steps_run > 1000);
  CHECK(result.steps_run < 1030);
  CHECK(result.states.rows() == result.steps_run + 1);
  CHECK(result.states.allFinite());
}

TEST_CASE("Rollout rejects bad arguments", "[domain][rollout]") {
  const GmrPolicy policy(LinearSystem(Eigen::Vector3d::Zero(), -1.0));
  const Eigen::Vector3d start(0.1, 0.0, 0.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(Rollout(policy, Eigen::Vector2d(0, 0), {}), InvalidArgument);
  CHECK_THROWS_AS(Rollout(policy, Eigen::Vector3d(nan, 0, 0), {}), InvalidArgument);
  CHECK_THROWS_AS(Rollout(policy, start, {.dt = 0.0}), InvalidArgument);
  CHECK_THROWS_AS(Rollout(policy, start, {.dt = nan}), InvalidArgument);
  CHECK_THROWS_AS(Rollout(policy, start, {.steps = 0}), InvalidArgument);
  CHECK_THROWS_AS(Rollout(policy, start, {.stop_speed = -1.0}), InvalidArgument);
}

}  // namespace boptgmm
