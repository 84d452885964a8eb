#pragma once
// The Environment contract: what every implementation (the point-mass fake,
// each MuJoCo task, the Environment over DDS) must show through the port alone, as
// application/include/boptgmm/application/ports/environment.h promises it.
//
// Use inside a TEST_CASE:
//   TEST_CASE("MuJoCo hatch keeps the Environment contract", "[adapters][mujoco]") {
//     CheckEnvironmentContract(*factory, {.moving_command = ...});
//   }
// Each promise is a SECTION, so Catch2 reruns the TEST_CASE body once per
// promise; the factory may be shared by all of them. The suite links
// boptgmm_allocation_counter (Step is checked to allocate nothing).

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include <Eigen/Core>
#include <catch2/catch.hpp>

#include "boptgmm/application/ports/environment.h"
#include "boptgmm/domain/bits.h"
#include "support/allocation_counter.h"

namespace boptgmm::testing {

/// What the suite needs to know about a task beyond the port.
struct EnvironmentContractOptions {
  /// A command that moves the end effector without ending the episode at
  /// once (m/s, object frame); the determinism checks replay it.
  Eigen::Vector3d moving_command = Eigen::Vector3d(0.02, 0.01, -0.01);
  /// Steps of `moving_command` the determinism checks take (or fewer, if the
  /// episode ends first).
  int moving_steps = 60;
  /// Whether the task draws its start from the episode seed (then two seeds
  /// must give different first observations).
  bool randomises_start = true;
  /// Whether every allocation the process makes while a Step runs is the
  /// environment's (a simulation): then Step must allocate nothing. False for
  /// a robot over DDS, whose middleware allocates on its own threads (and in a
  /// test, the served robot's too) while the counter counts the whole process;
  /// then the count must stay within max_allocations_per_step.
  bool whole_process_allocations_are_ours = true;
  /// When whole_process_allocations_are_ours is false: the most allocations
  /// per Step the whole process may make (over n steps, at most
  /// ceil(n * this)); the caller states where its figure comes from.
  double max_allocations_per_step = 0.0;
  /// Whether environments of one factory may run at the same time (a
  /// simulation). False for one robot cell: the concurrency section then runs
  /// its environments one after another, and still compares their results,
  /// and a section that makes a second environment deactivates the first.
  bool concurrent_environments = true;
};

namespace contract {

inline bool SameObservation(const Observation& a, const Observation& b) {
  return BitEqual(a.p_object_ee, b.p_object_ee) && BitEqual(a.p_world_ee, b.p_world_ee) &&
         BitEqual(a.f_world_wrist, b.f_world_wrist) &&
         BitEqual(a.tau_world_wrist, b.tau_world_wrist) && BitEqual(a.object_joint, b.object_joint) &&
         BitEqual(a.object_joint_velocity, b.object_joint_velocity) &&
         BitEqual(a.auxiliary_joint, b.auxiliary_joint) && BitEqual(a.time.count(), b.time.count());
}

inline bool SameResult(const StepResult& a, const StepResult& b) {
  return a.status == b.status && SameObservation(a.observation, b.observation);
}

inline bool Finite(const Observation& o) {
  return o.p_object_ee.allFinite() && o.p_world_ee.allFinite() && o.f_world_wrist.allFinite() &&
         o.tau_world_wrist.allFinite() && std::isfinite(o.object_joint) &&
         std::isfinite(o.object_joint_velocity) && std::isfinite(o.auxiliary_joint) &&
         std::isfinite(o.time.count());
}

inline Fnv1a& Add(Fnv1a& hash, const StepResult& result) {
  const Observation& o = result.observation;
  const double scalars[] = {o.object_joint, o.object_joint_velocity, o.auxiliary_joint,
                            o.time.count()};
  const int status = static_cast<int>(result.status);
  return hash.Add(o.p_object_ee)
      .Add(o.p_world_ee)
      .Add(o.f_world_wrist)
      .Add(o.tau_world_wrist)
      .Add(scalars, sizeof scalars)
      .Add(&status, sizeof status);
}

// The fingerprint of an episode: its first observation and every step of
// `command` until the episode ends or `steps` were taken.
inline std::uint64_t EpisodeFingerprint(Environment& environment, std::uint64_t seed,
                                        const Eigen::Vector3d& command, int steps) {
  Fnv1a hash;
  Add(hash, StepResult{environment.Reset(seed), EpisodeStatus::kRunning});
  for (int i = 0; i < steps; ++i) {
    const StepResult result = environment.Step(command);
    Add(hash, result);
    if (result.status != EpisodeStatus::kRunning) break;
  }
  return hash.value();
}

// Runs `body` in a child process with its stderr captured; returns the
// child's wait status and sets *err to what it wrote.
template <typename Body>
int RunInChild(Body body, std::string* err) {
  int pipe_fds[2];
  REQUIRE(pipe(pipe_fds) == 0);
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    // The test runner's own SIGABRT handler would report the child's abort
    // as a failure of the running test: the child dies the default way.
    std::signal(SIGABRT, SIG_DFL);
    close(pipe_fds[0]);
    dup2(pipe_fds[1], STDERR_FILENO);
    body();
    _exit(0);
  }
  close(pipe_fds[1]);
  char buffer[512];
  ssize_t got = 0;
  while ((got = read(pipe_fds[0], buffer, sizeof buffer)) > 0) {
    err->append(buffer, static_cast<std::size_t>(got));
  }
  close(pipe_fds[0]);
  int status = 0;
  REQUIRE(waitpid(child, &status, 0) == child);
  return status;
}

}  // namespace contract

/// Checks every promise of the Environment port against environments made by
/// `factory`.
inline void CheckEnvironmentContract(const EnvironmentFactory& factory,
                                     const EnvironmentContractOptions& options = {}) {
  using contract::SameObservation;
  using contract::SameResult;
  const EnvironmentInfo& info = factory.info();
  INFO("task '" << info.name << "'");
  const double period = info.control_period.count();

  SECTION("info() is consistent: valid, and the same from the factory and its environments") {
    std::string why;
    CHECK(info.IsValid(&why));
    INFO(why);
    CHECK(info.horizon > 0);
    CHECK(period > 0.0);
    CHECK(std::isfinite(info.success_threshold));
    CHECK((info.progress_unit == "m" || info.progress_unit == "rad"));
    const auto environment = factory.Create();
    const EnvironmentInfo& own = environment->info();
    CHECK(own.name == info.name);
    CHECK(own.horizon == info.horizon);
    CHECK(BitEqual(own.control_period.count(), period));
    CHECK(BitEqual(own.success_threshold, info.success_threshold));
    CHECK(own.progress_unit == info.progress_unit);
    CHECK(own.simulation_substeps == info.simulation_substeps);
  }

  // A fresh environment beside `in_hand`. Where environments of one factory
  // must not coexist active (one robot cell takes one controller at a time,
  // and refuses a second), the one in hand steps aside first; its next
  // Reset activates it again.
  const auto fresh_beside = [&](Environment& in_hand) {
    if (!options.concurrent_environments) in_hand.Deactivate();
    return factory.Create();
  };

  SECTION("Reset is a function of the episode seed alone") {
    const auto environment = factory.Create();
    const Observation first = environment->Reset(5);
    CHECK(first.time.count() == 0.0);
    CHECK(contract::Finite(first));
    // Another episode in between, ended or not, leaves no trace.
    environment->Reset(9);
    for (int i = 0; i < options.moving_steps; ++i) environment->Step(options.moving_command);
    CHECK(SameObservation(environment->Reset(5), first));
    // Nor does the instance: a fresh one starts the same episode.
    CHECK(SameObservation(fresh_beside(*environment)->Reset(5), first));
    // The whole episode, not only its start.
    const std::uint64_t again =
        contract::EpisodeFingerprint(*environment, 5, options.moving_command, options.moving_steps);
    CHECK(contract::EpisodeFingerprint(*fresh_beside(*environment), 5, options.moving_command,
                                       options.moving_steps) == again);
    if (options.randomises_start) {
      const Observation other = environment->Reset(6);
      CHECK_FALSE(BitEqual(other.p_object_ee, first.p_object_ee));
    }
  }

  SECTION("each step advances the observation time by one control period") {
    const auto environment = factory.Create();
    environment->Reset(3);
    for (int k = 1; k <= options.moving_steps; ++k) {
      const StepResult result = environment->Step(options.moving_command);
      INFO("step " << k);
      CHECK(result.observation.time.count() == static_cast<double>(k) * period);
      CHECK(contract::Finite(result.observation));
      if (result.status != EpisodeStatus::kRunning) break;
    }
  }

  SECTION("an idle episode ends with kHorizon after exactly horizon steps") {
    const auto environment = factory.Create();
    environment->Reset(4);
    int running = 0;
    StepResult result;
    for (int k = 1; k <= info.horizon; ++k) {
      result = environment->Step(Eigen::Vector3d::Zero());
      if (result.status != EpisodeStatus::kRunning) break;
      ++running;
    }
    CHECK(running == info.horizon - 1);
    CHECK(result.status == EpisodeStatus::kHorizon);
    CHECK(result.observation.time.count() == static_cast<double>(info.horizon) * period);
    CHECK(environment->FailureMessage().empty());
  }

  SECTION("Step after the end changes nothing and returns the final status") {
    const auto environment = factory.Create();
    environment->Reset(4);
    StepResult last;
    for (int k = 0; k < info.horizon; ++k) last = environment->Step(Eigen::Vector3d::Zero());
    REQUIRE(last.status == EpisodeStatus::kHorizon);
    for (const Eigen::Vector3d& command :
         {Eigen::Vector3d(0.1, 0.0, 0.0), Eigen::Vector3d(0.0, -0.2, 0.05),
          Eigen::Vector3d(std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0)}) {
      CHECK(SameResult(environment->Step(command), last));
    }
    CHECK(environment->FailureMessage().empty());
  }

  SECTION("a non-finite command ends the episode with kSimulationError and a message") {
    constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
    constexpr double kInf = std::numeric_limits<double>::infinity();
    const auto environment = factory.Create();
    for (int axis = 0; axis < 3; ++axis) {
      for (const double bad : {kNan, kInf, -kInf}) {
        INFO("axis " << axis << ", value " << bad);
        environment->Reset(7);
        const StepResult before = environment->Step(options.moving_command);
        REQUIRE(before.status == EpisodeStatus::kRunning);
        CHECK(environment->FailureMessage().empty());
        Eigen::Vector3d command = options.moving_command;
        command(axis) = bad;
        const StepResult refused = environment->Step(command);
        CHECK(refused.status == EpisodeStatus::kSimulationError);
        // Nothing moved: the observation is the one before the command.
        CHECK(SameObservation(refused.observation, before.observation));
        const std::string message = environment->FailureMessage();
        CHECK(message.find("non-finite") != std::string::npos);
        CHECK(SameResult(environment->Step(options.moving_command), refused));
        // A reset starts afresh.
        environment->Reset(7);
        CHECK(environment->FailureMessage().empty());
        CHECK(environment->Step(options.moving_command).status == EpisodeStatus::kRunning);
      }
    }
  }

  SECTION("a factory hands out active environments; lifecycle calls are idempotent") {
    const auto environment = factory.Create();
    CHECK(environment->state() == EnvironmentState::kActive);
    environment->Configure();
    environment->Activate();
    CHECK(environment->state() == EnvironmentState::kActive);
    environment->Deactivate();
    CHECK(environment->state() == EnvironmentState::kInactive);
    environment->Deactivate();
    CHECK(environment->state() == EnvironmentState::kInactive);
    // Reset activates again and starts the same episode as a fresh one.
    const Observation first = environment->Reset(5);
    CHECK(environment->state() == EnvironmentState::kActive);
    CHECK(SameObservation(first, fresh_beside(*environment)->Reset(5)));
  }

  SECTION("Halt from another thread ends the running episode as kAborted") {
    const auto environment = factory.Create();
    environment->Reset(8);
    const StepResult before = environment->Step(options.moving_command);
    REQUIRE(before.status == EpisodeStatus::kRunning);
    std::thread halter([&] { environment->Halt(); });
    halter.join();
    const StepResult halted = environment->Step(options.moving_command);
    CHECK(halted.status == EpisodeStatus::kAborted);
    CHECK(environment->FailureMessage().find("halted") != std::string::npos);
    CHECK(SameResult(environment->Step(options.moving_command), halted));
    // A Halt belongs to its episode: the next one runs.
    environment->Reset(8);
    CHECK(environment->FailureMessage().empty());
    CHECK(environment->Step(options.moving_command).status == EpisodeStatus::kRunning);
    // Deactivating in mid-episode aborts it too.
    environment->Deactivate();
    CHECK(environment->Step(options.moving_command).status == EpisodeStatus::kAborted);
    CHECK_FALSE(environment->FailureMessage().empty());
  }

  SECTION("Step is noexcept and allocates nothing") {
    // The allowed count over `steps` Steps: none, or the stated bound for a
    // process whose other threads allocate too.
    const auto allowed = [&options](int steps) -> std::int64_t {
      if (options.whole_process_allocations_are_ours) return 0;
      return static_cast<std::int64_t>(std::ceil(steps * options.max_allocations_per_step));
    };
    const auto environment = factory.Create();
    const Eigen::Vector3d still = Eigen::Vector3d::Zero();
    static_assert(noexcept(environment->Step(still)));
    environment->Reset(2);
    std::int64_t allocations = 0;
    {
      ScopedAllocationCount count;
      for (int k = 0; k < info.horizon + 3; ++k) {
        const StepResult result = environment->Step(k % 2 == 0 ? options.moving_command : still);
        KeepAlive(&result);
      }
      count.Stop();
      allocations = count.count();
    }
    INFO((info.horizon + 3) << " steps");
    CHECK(allocations <= allowed(info.horizon + 3));
    // The refusal path too (a fresh episode, so the refusal really happens).
    environment->Reset(2);
    {
      ScopedAllocationCount count;
      Eigen::Vector3d bad = Eigen::Vector3d::Zero();
      bad.y() = std::numeric_limits<double>::quiet_NaN();
      const StepResult result = environment->Step(bad);
      KeepAlive(&result);
      count.Stop();
      allocations = count.count();
      CHECK(result.status == EpisodeStatus::kSimulationError);
    }
    CHECK(allocations <= allowed(1));
  }

  SECTION("environments of one factory run concurrently with the same results") {
    INFO((options.concurrent_environments ? "concurrently" : "one after another"));
    const std::vector<std::uint64_t> seeds = {11, 12, 13, 14, 15, 16};
    std::vector<std::uint64_t> serial(seeds.size());
    {
      const auto environment = factory.Create();
      for (std::size_t i = 0; i < seeds.size(); ++i) {
        serial[i] = contract::EpisodeFingerprint(*environment, seeds[i], options.moving_command,
                                                 info.horizon);
      }
    }
    std::vector<std::uint64_t> parallel(seeds.size());
    std::vector<std::thread> threads;
    constexpr std::size_t kThreads = 3;
    for (std::size_t t = 0; t < kThreads; ++t) {
      const auto run = [&, t] {
        const auto environment = factory.Create();  // Create is thread-safe too
        for (std::size_t i = t; i < seeds.size(); i += kThreads) {
          parallel[i] = contract::EpisodeFingerprint(*environment, seeds[i],
                                                     options.moving_command, info.horizon);
        }
      };
      // One robot cell runs one environment at a time: each thread in turn.
      threads.emplace_back(run);
      if (!options.concurrent_environments) threads.back().join();
    }
    for (std::thread& thread : threads) {
      if (thread.joinable()) thread.join();
    }
    CHECK(parallel == serial);
  }

  SECTION("Step before a successful Reset terminates the program with a message") {
    // Made here, stepped in the child: a child forked from a process whose
    // other threads run (a DDS participant's, a served robot's) has only the
    // forking thread and cannot make middleware entities of its own.
    const auto environment = factory.Create();
    std::string err;
    const int status = contract::RunInChild(
        [&environment] { environment->Step(Eigen::Vector3d::Zero()); }, &err);
    INFO("child's stderr: " << err);
    CHECK(WIFSIGNALED(status));
    CHECK((WIFSIGNALED(status) && WTERMSIG(status) == SIGABRT));
    CHECK(err.find("Environment::Step called before a successful Reset") != std::string::npos);
  }
}

}  // namespace boptgmm::testing
