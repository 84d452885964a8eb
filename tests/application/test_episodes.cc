// The episode use-cases against a fake environment, and the thread pool that
// runs them in parallel.

#include <atomic>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>
#include <vector>

#include <catch2/catch.hpp>

#include "boptgmm/application/episodes.h"
#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/gmm.h"
#include "boptgmm/domain/random.h"
#include "boptgmm/infrastructure/thread_pool_executor.h"
#include "fake_environment.h"

namespace boptgmm {
namespace {

// A point mass from x in [0, 0.5) on the x axis; success at x = 1; it
// leaves the workspace beyond 10 m.
testing::PointMassTask LineTask(int horizon) {
  return {.horizon = horizon,
          .start = [](RandomEngine& rng) { return Eigen::Vector3d(0.5 * UniformUnit(rng), 0.0, 0.0); },
          .outside = [](const Eigen::Vector3d& p) { return p.norm() > 10.0; }};
}


// ṡ = 0.5 (g − s) towards g = (2, 0, 0): reaches x = 1 from x ∈ [0, 0.5]
// in a seed-dependent number of steps.
GmrPolicy AttractorPolicy() {
  Eigen::VectorXd mean(6);
  mean << 2.0, 0.0, 0.0, 0.0, 0.0, 0.0;
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(6, 6);
  cov.topLeftCorner(3, 3) = Eigen::Matrix3d::Identity();
  cov.bottomLeftCorner(3, 3) = -0.5 * Eigen::Matrix3d::Identity();
  cov.topRightCorner(3, 3) = -0.5 * Eigen::Matrix3d::Identity();
  cov.bottomRightCorner(3, 3) = Eigen::Matrix3d::Identity();
  return GmrPolicy(Gmm(Eigen::VectorXd::Ones(1), {mean}, {cov}, 3));
}

}  // namespace

TEST_CASE("RunEpisode ends with the environment's reason and step count", "[application][episodes]") {
  testing::PointMassEnvironment environment(LineTask(50));

  SECTION("moving at 1 m/s from x0 reaches x = 1 after about (1 - x0) / 0.1 steps") {
    testing::ConstantController controller(Eigen::Vector3d(1.0, 0.0, 0.0));
    const EpisodeOutcome outcome = RunEpisode(environment, controller, 3);
    RandomEngine rng(3);
    const double x0 = 0.5 * UniformUnit(rng);
    CHECK(outcome.reason == EpisodeStatus::kSuccess);
    CHECK(outcome.success());
    int expected = 0;  // the same arithmetic as the fake: x += 1.0 * 0.1 per step
    for (double x = x0; x < 1.0; x += 1.0 * 0.1) ++expected;
    CHECK(outcome.steps == expected);
    CHECK(expected >= 5);
    CHECK(outcome.final_progress >= 1.0);
    CHECK(outcome.seed == 3u);
  }
  SECTION("standing still runs out the horizon") {
    testing::ConstantController controller(Eigen::Vector3d::Zero());
    const EpisodeOutcome outcome = RunEpisode(environment, controller, 3);
    CHECK(outcome.reason == EpisodeStatus::kHorizon);
    CHECK(outcome.steps == 50);
    CHECK_FALSE(outcome.success());
  }
  SECTION("flying away leaves the workspace") {
    testing::ConstantController controller(Eigen::Vector3d(0.0, 0.0, 60.0));
    const EpisodeOutcome outcome = RunEpisode(environment, controller, 3);
    CHECK(outcome.reason == EpisodeStatus::kLeftWorkspace);
    CHECK(outcome.steps == 2);  // |z| = 6, then 12 > 10
  }
  SECTION("a NaN command is a simulation error with the environment's message") {
    testing::ConstantController controller(Eigen::Vector3d(std::numeric_limits<double>::quiet_NaN(), 0, 0));
    const EpisodeOutcome outcome = RunEpisode(environment, controller, 3);
    CHECK(outcome.reason == EpisodeStatus::kSimulationError);
    CHECK(outcome.message == "non-finite velocity command (nan, 0, 0) m/s");
  }
}

TEST_CASE("RunEpisode records every step when asked", "[application][episodes]") {
  testing::PointMassEnvironment environment(LineTask(50));
  testing::ConstantController controller(Eigen::Vector3d(0.0, 1.0, 0.0));
  const EpisodeOutcome outcome = RunEpisode(environment, controller, 9, {.record_trajectory = true});
  REQUIRE(outcome.steps == 50);
  REQUIRE(outcome.trajectory.size() == 51u);
  CHECK(outcome.trajectory[0].command.y() == 1.0);
  CHECK(outcome.trajectory[10].observation.p_object_ee.y() == Approx(1.0));
  CHECK(outcome.trajectory[50].command.isZero());
  CHECK(outcome.trajectory[50].observation.time.count() == Approx(5.0));
}

TEST_CASE("EvaluatePolicy gives the same outcomes for any worker count", "[application][episodes]") {
  testing::PointMassFactory factory(LineTask(100));
  const GmrPolicy policy = AttractorPolicy();
  const std::vector<std::uint64_t> seeds = EpisodeSeeds(42, 37);
  SerialExecutor serial;
  const EvaluationSummary reference = EvaluatePolicy(policy, factory, seeds, serial);
  REQUIRE(reference.episodes == 37);
  CHECK(reference.successes == 37);
  std::set<int> lengths;
  for (const EpisodeOutcome& o : reference.outcomes) lengths.insert(o.steps);
  CHECK(lengths.size() > 1u);  // outcomes really depend on the seed

  for (int workers : {2, 3}) {
    ThreadPoolExecutor pool(workers);
    const EvaluationSummary parallel = EvaluatePolicy(policy, factory, seeds, pool);
    REQUIRE(parallel.outcomes.size() == reference.outcomes.size());
    for (std::size_t i = 0; i < seeds.size(); ++i) {
      CHECK(parallel.outcomes[i].seed == seeds[i]);
      CHECK(parallel.outcomes[i].steps == reference.outcomes[i].steps);
      CHECK(parallel.outcomes[i].final_progress == reference.outcomes[i].final_progress);
    }
    CHECK(parallel.mean_steps == reference.mean_steps);
  }
}

TEST_CASE("EvaluatePolicy rejects a policy that is not three-dimensional", "[application][episodes]") {
  testing::PointMassFactory factory(LineTask(10));
  SerialExecutor serial;
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(4);
  const GmrPolicy policy(Gmm(Eigen::VectorXd::Ones(1), {mean}, {Eigen::MatrixXd::Identity(4, 4)}, 2));
  CHECK_THROWS_AS(EvaluatePolicy(policy, factory, EpisodeSeeds(1, 2), serial), InvalidArgument);
}

TEST_CASE("Summarise leaves aborted episodes out of every count but their own",
          "[application][episodes]") {
  std::vector<EpisodeOutcome> outcomes(6);
  for (int i = 0; i < 6; ++i) {
    outcomes[i].reason = i < 3 ? EpisodeStatus::kSuccess
                               : (i == 3 ? EpisodeStatus::kHorizon : EpisodeStatus::kAborted);
    outcomes[i].steps = i < 4 ? 100 : 7;
  }
  const EvaluationSummary summary = Summarise(outcomes);
  CHECK(summary.episodes == 4);
  CHECK(summary.successes == 3);
  CHECK(summary.success_rate == 0.75);
  CHECK(summary.mean_steps == 100.0);
  CHECK(summary.aborted == 2);
  CHECK(summary.reasons.at("aborted") == 2);
  CHECK(summary.outcomes.size() == 6u);
  CHECK(summary.Report().find("(2 aborted, not counted)") != std::string::npos);
}

TEST_CASE("Summarise counts reasons and the Wilson interval", "[application][episodes]") {
  std::vector<EpisodeOutcome> outcomes(10);
  for (int i = 0; i < 10; ++i) {
    outcomes[i].reason = i < 8 ? EpisodeStatus::kSuccess
                               : (i == 8 ? EpisodeStatus::kHorizon : EpisodeStatus::kSimulationError);
    outcomes[i].steps = 10 * (i + 1);
  }
  const EvaluationSummary summary = Summarise(outcomes);
  CHECK(summary.episodes == 10);
  CHECK(summary.successes == 8);
  CHECK(summary.success_rate == 0.8);
  CHECK(summary.mean_steps == 55.0);
  CHECK(summary.simulation_errors == 1);
  CHECK(summary.reasons.at("success") == 8);
  CHECK(summary.reasons.at("horizon") == 1);
  CHECK(summary.reasons.at("simulation_error") == 1);
  CHECK(summary.reasons.count("left_workspace") == 0u);
  // Wilson 95 % for 8/10: 0.4902 .. 0.9433.
  CHECK(summary.interval.low == Approx(0.49016).margin(1e-4));
  CHECK(summary.interval.high == Approx(0.94332).margin(1e-4));
}

TEST_CASE("WilsonInterval at the extremes and on bad input", "[application][episodes]") {
  const ProportionInterval none = WilsonInterval(0, 20);
  CHECK(none.low == 0.0);
  CHECK(none.high == Approx(0.16113).margin(1e-4));
  const ProportionInterval all = WilsonInterval(20, 20);
  CHECK(all.high == 1.0);
  CHECK(all.low == Approx(0.83887).margin(1e-4));
  CHECK(WilsonInterval(0, 0).low == 0.0);
  CHECK(WilsonInterval(0, 0).high == 1.0);
  CHECK_THROWS_AS(WilsonInterval(3, 2), InvalidArgument);
  CHECK_THROWS_AS(WilsonInterval(-1, 2), InvalidArgument);
}

TEST_CASE("EpisodeSeeds derives one seed per episode", "[application][episodes]") {
  const std::vector<std::uint64_t> seeds = EpisodeSeeds(7, 3);
  REQUIRE(seeds.size() == 3u);
  CHECK(seeds[1] == DeriveSeed(7, 1));
  CHECK(seeds[0] != seeds[1]);
  CHECK(EpisodeSeeds(7, 0).empty());
  CHECK_THROWS_AS(EpisodeSeeds(7, -1), InvalidArgument);
}

TEST_CASE("ThreadPool runs every index once on distinct workers", "[application][thread_pool]") {
  for (int workers : {1, 2, 4}) {
    ThreadPool pool(workers);
    REQUIRE(pool.num_workers() == workers);
    for (int round = 0; round < 3; ++round) {  // the pool is reusable
      std::vector<std::atomic<int>> hits(200);
      std::vector<std::atomic<int>> busy(static_cast<std::size_t>(workers));
      std::atomic<bool> overlap{false};
      pool.ForEach(200, [&](int index, int worker) {
        if (busy[static_cast<std::size_t>(worker)].fetch_add(1) != 0) overlap = true;
        hits[static_cast<std::size_t>(index)].fetch_add(1);
        busy[static_cast<std::size_t>(worker)].fetch_sub(1);
      });
      for (const auto& h : hits) CHECK(h.load() == 1);
      CHECK_FALSE(overlap.load());
    }
  }
}

TEST_CASE("ThreadPool rethrows the first exception and skips the rest", "[application][thread_pool]") {
  // With one worker the order is fixed, so exactly the tasks after the
  // failing one are skipped. (With two, how many the other worker starts
  // before it sees the failure depends on scheduling.)
  ThreadPool serial(1);
  std::atomic<int> started{0};
  CHECK_THROWS_WITH(serial.ForEach(1000,
                                   [&](int index, int) {
                                     ++started;
                                     if (index == 3) throw std::runtime_error("task 3 failed");
                                   }),
                    "task 3 failed");
  CHECK(started.load() == 4);
  ThreadPool pool(2);
  CHECK_THROWS_WITH(pool.ForEach(1000,
                                 [&](int index, int) {
                                   if (index == 3) throw std::runtime_error("task 3 failed");
                                 }),
                    "task 3 failed");
  std::atomic<int> after{0};
  pool.ForEach(5, [&](int, int) { ++after; });  // the pool is still usable
  CHECK(after.load() == 5);
}

}  // namespace boptgmm
