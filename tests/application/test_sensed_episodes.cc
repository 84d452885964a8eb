// Episodes judged by a success sensor (RunEpisode with EpisodeOptions::
// sensor, RunEpisodes and EvaluatePolicy with a SuccessSensorFactory),
// against a ramp environment whose joint opens by a fixed step and the
// scripted fake sensor; and the SuccessSensor contract on that fake.

#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>

#include "boptgmm/application/episodes.h"
#include "boptgmm/domain/bits.h"
#include "boptgmm/infrastructure/thread_pool_executor.h"
#include "contracts/success_sensor_contract.h"
#include "fake_environment.h"
#include "fake_success_sensor.h"
#include "support/allocation_counter.h"

namespace boptgmm {
namespace {

using testing::ConstantController;
using testing::FakeSensorInfo;
using testing::FakeSensorLog;
using testing::FakeSensorScript;
using testing::FakeSuccessSensor;
using testing::FakeSuccessSensorFactory;
using testing::RampFactory;
using testing::RampTask;

class AlwaysStop final : public StopRequest {
 private:
  bool DoRequested() const noexcept override { return true; }
};

// One ramp environment, one fake sensor and a still controller; the ramp
// opens 0.0625 m per 0.125 s step whatever is commanded.
struct Bench {
  explicit Bench(RampTask task, FakeSensorScript script = {},
                 SuccessSensorInfo info = FakeSensorInfo(0.5))
      : factory(task), environment(factory.Create()),
        sensor(std::move(info), std::move(script), &log) {}

  EpisodeOutcome Run(std::uint64_t seed = 3, EpisodeOptions options = {}) {
    options.sensor = &sensor;
    return RunEpisode(*environment, controller, seed, options);
  }

  RampFactory factory;
  std::unique_ptr<Environment> environment;
  FakeSensorLog log;
  FakeSuccessSensor sensor;
  ConstantController controller{Eigen::Vector3d(0.01, 0.0, 0.0)};
};

TEST_CASE("Without a sensor an episode is the environment's and measures nothing",
          "[application][episodes][sensor]") {
  RampFactory factory({.success_threshold = 0.5});
  const auto environment = factory.Create();
  ConstantController controller(Eigen::Vector3d::Zero());
  const EpisodeOutcome outcome = RunEpisode(*environment, controller, 1);
  CHECK(outcome.reason == EpisodeStatus::kSuccess);
  CHECK(outcome.steps == 8);
  CHECK(outcome.final_progress == 0.5);
  CHECK(std::isnan(outcome.measured_progress));
  CHECK(outcome.message.empty());
}

TEST_CASE("The sensor decides success, not the environment's joint",
          "[application][episodes][sensor]") {
  SECTION("the joint never reaches the environment's threshold, the sensor sees success") {
    // Sensor progress = joint + 0.25 reaches 0.5 at step 4 (joint 0.25):
    // halted there, no further step.
    Bench bench({.horizon = 40, .end_on_success = false}, {.offset = 0.25});
    const EpisodeOutcome outcome = bench.Run();
    CHECK(outcome.reason == EpisodeStatus::kSuccess);
    CHECK(outcome.steps == 4);
    CHECK(bench.factory.log.steps == 4);
    CHECK(bench.factory.log.halts == 1);
    CHECK(outcome.final_progress == 0.25);
    CHECK(outcome.measured_progress == 0.5);
    CHECK(bench.log.samples == 4);
    CHECK(bench.log.finishes == 1);
    CHECK(outcome.message.empty());
  }
  SECTION("with a stop margin the episode runs on until the threshold is passed by it") {
    // Sensor progress = joint + 0.25 passes 0.5 at step 4, 0.5 + 0.1 only at
    // step 6 (0.625): halted there, judged a success at 0.625.
    SuccessSensorInfo info = FakeSensorInfo(0.5);
    info.stop_margin = 0.1;
    Bench bench({.horizon = 40, .end_on_success = false}, {.offset = 0.25}, info);
    const EpisodeOutcome outcome = bench.Run();
    CHECK(outcome.reason == EpisodeStatus::kSuccess);
    CHECK(outcome.steps == 6);
    CHECK(bench.factory.log.halts == 1);
    CHECK(outcome.final_progress == 0.375);
    CHECK(outcome.measured_progress == 0.625);
  }
  SECTION("a negative or non-finite stop margin is refused") {
    for (const double margin : {-0.01, std::numeric_limits<double>::infinity()}) {
      SuccessSensorInfo info = FakeSensorInfo(0.5);
      info.stop_margin = margin;
      std::string why;
      CHECK_FALSE(info.IsValid(&why));
      CHECK(why.find("stop_margin") != std::string::npos);
    }
  }
  SECTION("the environment reports success, the sensor measures less") {
    // The ramp succeeds at step 8 (joint 0.5); the sensor sees 0.5 − 0.375.
    Bench bench({.horizon = 40, .success_threshold = 0.5}, {.offset = -0.375});
    const EpisodeOutcome outcome = bench.Run();
    CHECK(outcome.reason == EpisodeStatus::kHorizon);
    CHECK(outcome.steps == 8);
    CHECK(bench.factory.log.halts == 0);
    CHECK(outcome.final_progress == 0.5);
    CHECK(outcome.measured_progress == 0.125);
    CHECK(outcome.message ==
          "the environment reported success; the success sensor measured 0.125 < 0.5 m");
    CHECK(bench.log.samples == 7);  // not after the step that ended the episode
  }
  SECTION("the environment runs to its horizon, below the sensor's threshold too") {
    Bench bench({.horizon = 6, .end_on_success = false}, {.offset = 0.0});
    const EpisodeOutcome outcome = bench.Run();
    CHECK(outcome.reason == EpisodeStatus::kHorizon);
    CHECK(outcome.steps == 6);
    CHECK(outcome.measured_progress == 0.375);
    CHECK(outcome.message.empty());
    CHECK(bench.factory.log.halts == 0);
  }
  SECTION("the environment runs to its horizon, the sensor sees success only at the end") {
    // A horizon of 6 ends the ramp at joint 0.375; the sensor's +0.25 sees
    // 0.625 only at Finish (sampling every 8th step never samples).
    Bench bench({.horizon = 6, .end_on_success = false}, {.offset = 0.25},
                FakeSensorInfo(0.5, 0.25, 8));
    const EpisodeOutcome outcome = bench.Run();
    CHECK(outcome.reason == EpisodeStatus::kSuccess);
    CHECK(outcome.steps == 6);
    CHECK(bench.log.samples == 0);
    CHECK(outcome.measured_progress == 0.625);
  }
}

TEST_CASE("The sensor is sampled after every k-th running step", "[application][episodes][sensor]") {
  Bench bench({.horizon = 20, .end_on_success = false}, {.offset = -10.0},
              FakeSensorInfo(0.5, 0.25, 3));
  const EpisodeOutcome outcome = bench.Run();
  CHECK(outcome.steps == 20);
  CHECK(bench.log.samples == 6);  // after steps 3, 6, …, 18
  CHECK(bench.log.starts == 1);
  CHECK(bench.log.finishes == 1);
}

TEST_CASE("A sensor that cannot see aborts the episode", "[application][episodes][sensor]") {
  SECTION("invalid at the start: aborted at 0 steps, nothing moved") {
    Bench bench({.horizon = 20}, {.invalid_start = true});
    const EpisodeOutcome outcome = bench.Run();
    CHECK(outcome.reason == EpisodeStatus::kAborted);
    CHECK(outcome.steps == 0);
    CHECK(bench.factory.log.steps == 0);
    CHECK(bench.log.finishes == 0);
    CHECK(std::isnan(outcome.measured_progress));
    CHECK(outcome.message == "success sensor: moving_tag_not_seen in 3 of 3 frames at the start");
  }
  SECTION("invalid for longer than the grace period: halted and aborted") {
    // Valid up to step 4 (t = 0.5 s, progress 0.25); invalid from step 5:
    // at step 6 (0.25 s later, not more) it goes on, at step 7 it aborts.
    Bench bench({.horizon = 40, .end_on_success = false},
                {.invalid_from_sample = 5, .problem = SensingProblem::kStaticTagNotSeen});
    const EpisodeOutcome outcome = bench.Run();
    CHECK(outcome.reason == EpisodeStatus::kAborted);
    CHECK(outcome.steps == 7);
    CHECK(bench.factory.log.steps == 7);
    CHECK(bench.factory.log.halts == 1);
    CHECK(bench.log.finishes == 0);
    CHECK(outcome.final_progress == 7 * 0.0625);
    CHECK(outcome.measured_progress == 0.25);  // the last valid sample
    CHECK(outcome.message ==
          "success sensor: static_tag_not_seen in 3 of 3 frames for more than 0.25 s");
  }
  SECTION("invalid from the first sample on: the grace period counts from the start") {
    Bench bench({.horizon = 40, .end_on_success = false}, {.invalid_from_sample = 1});
    const EpisodeOutcome outcome = bench.Run();
    CHECK(outcome.reason == EpisodeStatus::kAborted);
    CHECK(outcome.steps == 3);  // 0.375 s > 0.25 s after Start's valid reference
    CHECK(outcome.measured_progress == 0.0);  // Start's reference
  }
  SECTION("short gaps within the grace period do not abort") {
    Bench bench({.horizon = 30, .end_on_success = false},
                {.offset = -10.0, .invalid_samples = {2, 3, 10, 11, 20}});
    const EpisodeOutcome outcome = bench.Run();
    CHECK(outcome.reason == EpisodeStatus::kHorizon);
    CHECK(outcome.steps == 30);
    CHECK(bench.factory.log.halts == 0);
    CHECK(outcome.measured_progress == 30 * 0.0625 - 10.0);
  }
  SECTION("invalid at the end: aborted, keeping the last valid measurement") {
    Bench bench({.horizon = 8, .end_on_success = false}, {.invalid_finish = true});
    const EpisodeOutcome outcome = bench.Run();
    CHECK(outcome.reason == EpisodeStatus::kAborted);
    CHECK(outcome.steps == 8);
    CHECK(outcome.measured_progress == 7 * 0.0625);
    CHECK(outcome.message == "success sensor: moving_tag_not_seen in 3 of 3 frames at the end");
  }
  SECTION("unavailable at the start or the end: SensorUnavailable passes") {
    Bench start({.horizon = 8}, {.unavailable_at_start = true});
    CHECK_THROWS_AS(start.Run(), SensorUnavailable);
    CHECK(start.factory.log.steps == 0);
    Bench finish({.horizon = 8, .end_on_success = false}, {.unavailable_at_finish = true});
    CHECK_THROWS_AS(finish.Run(), SensorUnavailable);
  }
}

TEST_CASE("A sensor whose info is not valid is refused before the reset",
          "[application][episodes][sensor]") {
  Bench bench({.horizon = 8}, {}, FakeSensorInfo(0.5, 0.25, 0));
  try {
    bench.Run();
    FAIL("expected InvalidArgument");
  } catch (const InvalidArgument& e) {
    CHECK(std::string(e.what()).find("sample_every_steps must be >= 1, got 0") !=
          std::string::npos);
  }
  CHECK(bench.factory.log.resets == 0);
}

TEST_CASE("The environment's own failures stand without asking the sensor at the end",
          "[application][episodes][sensor]") {
  SECTION("a simulation error") {
    Bench bench({.horizon = 40, .end_on_success = false, .simulation_error_at = 5});
    const EpisodeOutcome outcome = bench.Run();
    CHECK(outcome.reason == EpisodeStatus::kSimulationError);
    CHECK(outcome.steps == 5);
    CHECK(outcome.message == "ramp: diverged (scripted)");
    CHECK(bench.log.finishes == 0);
    CHECK(std::isnan(outcome.measured_progress));
  }
  SECTION("a halt on a stop request") {
    Bench bench({.horizon = 40, .end_on_success = false});
    const AlwaysStop stop;
    const EpisodeOutcome outcome = bench.Run(3, {.halt_on = &stop});
    CHECK(outcome.reason == EpisodeStatus::kAborted);
    CHECK(bench.log.finishes == 0);
    CHECK(outcome.measured_progress == 0.0);  // Start's reference, the last seen
  }
}

// Counts allocations from an episode's first step to its end (a step that
// ends it, or a Halt).
struct LoopCounter {
  std::optional<testing::ScopedAllocationCount> count;
  std::int64_t allocations = -1;
  static void Begin(void* self) { static_cast<LoopCounter*>(self)->count.emplace(); }
  static void End(void* self) {
    auto* counter = static_cast<LoopCounter*>(self);
    if (!counter->count || counter->allocations >= 0) return;
    counter->count->Stop();
    counter->allocations = counter->count->count();
  }
};

TEST_CASE("A sensor-judged control loop allocates nothing", "[application][episodes][sensor]") {
  struct Case {
    const char* name;
    RampTask task;
    FakeSensorScript script;
    EpisodeStatus reason;
    int steps;
  };
  const std::vector<Case> cases = {
      {"to the horizon with gaps", {.horizon = 200, .end_on_success = false},
       {.offset = -100.0, .invalid_samples = {3, 4, 50, 51}}, EpisodeStatus::kHorizon, 200},
      {"halted at the sensor's success", {.horizon = 200, .end_on_success = false},
       {.offset = 0.0}, EpisodeStatus::kSuccess, 8},
      {"halted after the grace period", {.horizon = 200, .end_on_success = false},
       {.offset = -100.0, .invalid_from_sample = 40}, EpisodeStatus::kAborted, 42},
  };
  for (const Case& c : cases) {
    INFO(c.name);
    Bench bench(c.task, c.script, FakeSensorInfo(0.5));
    LoopCounter counter;
    bench.factory.log.hook_context = &counter;
    bench.factory.log.on_first_step = &LoopCounter::Begin;
    bench.factory.log.on_last_step = &LoopCounter::End;
    const EpisodeOutcome outcome = bench.Run(3, {.record_trajectory = true});
    CHECK(outcome.reason == c.reason);
    CHECK(outcome.steps == c.steps);
    CHECK(outcome.trajectory.size() == static_cast<std::size_t>(c.steps) + 1);
    CHECK(counter.allocations == 0);
  }
}

TEST_CASE("RunEpisodes and EvaluatePolicy give each worker its own sensor",
          "[application][episodes][sensor]") {
  const RampTask task{.horizon = 12, .end_on_success = false};
  const RampFactory environments(task);
  const ControllerFactory controllers = [] {
    return std::make_unique<ConstantController>(Eigen::Vector3d::Zero());
  };
  const std::vector<std::uint64_t> seeds = EpisodeSeeds(5, 9);
  // Sensor 0 (worker 0's first) loses its tags at sample 2; it is remade.
  const auto run = [&](int workers) {
    const FakeSuccessSensorFactory sensors(FakeSensorInfo(0.5),
                                           {{.offset = 0.0, .invalid_from_sample = 2}, {}});
    ThreadPoolExecutor executor(workers);
    std::vector<EpisodeOutcome> outcomes =
        RunEpisodes(environments, controllers, seeds, executor, {}, &sensors);
    return std::make_pair(std::move(outcomes), sensors.log.created.load());
  };
  const auto [serial, serial_created] = run(1);
  REQUIRE(serial.size() == seeds.size());
  CHECK(serial[0].reason == EpisodeStatus::kAborted);
  CHECK(serial_created == 2);
  for (std::size_t i = 1; i < serial.size(); ++i) {
    INFO("episode " << i);
    CHECK(serial[i].reason == EpisodeStatus::kSuccess);  // 0.5 m at step 8
    CHECK(serial[i].steps == 8);
    CHECK(serial[i].measured_progress == 0.5);
  }
  const auto [parallel, parallel_created] = run(3);
  CHECK(parallel_created >= 2);
  int aborted = 0;
  for (std::size_t i = 0; i < parallel.size(); ++i) {
    if (parallel[i].reason == EpisodeStatus::kAborted) {
      ++aborted;
      continue;
    }
    CHECK(parallel[i].steps == 8);
  }
  CHECK(aborted == 1);

  SECTION("one sensor for several workers is refused") {
    ThreadPoolExecutor executor(2);
    FakeSuccessSensor shared(FakeSensorInfo(0.5), {});
    CHECK_THROWS_AS(RunEpisodes(environments, controllers, seeds, executor, {.sensor = &shared}),
                    InvalidArgument);
  }
  SECTION("the summary counts the episodes the sensor judged") {
    const EvaluationSummary summary = Summarise(serial);
    CHECK(summary.episodes == 8);
    CHECK(summary.aborted == 1);
    CHECK(summary.sensed == 8);
    CHECK(summary.successes == 8);
    CHECK(summary.Report().find("; 8 judged by the success sensor") != std::string::npos);
    CHECK(Summarise(std::vector<EpisodeOutcome>(1)).sensed == 0);
  }
}

TEST_CASE("The scripted fake keeps the SuccessSensor contract", "[application][contract][sensor]") {
  std::vector<Observation> episode(12);
  for (std::size_t i = 0; i < episode.size(); ++i) {
    episode[i].object_joint = 0.05 * static_cast<double>(i);
    episode[i].time = std::chrono::duration<double>(0.1 * static_cast<double>(i));
  }
  SECTION("always valid") {
    const FakeSuccessSensorFactory factory(FakeSensorInfo(0.5), {{.offset = 0.125}});
    testing::CheckSuccessSensorContract(factory, {.episode = episode, .window = 3});
  }
  SECTION("with invalid samples") {
    const FakeSuccessSensorFactory factory(FakeSensorInfo(0.5),
                                           {{.invalid_samples = {2, 5}, .window = 4}});
    testing::CheckSuccessSensorContract(factory, {.episode = episode, .window = 4});
  }
}

}  // namespace
}  // namespace boptgmm
