#pragma once
// A point-mass task behind the Environment port and a constant controller,
// for use-case tests that need episodes without a simulator.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>

#include <Eigen/Core>

#include "boptgmm/application/ports/environment.h"
#include "boptgmm/application/ports/episode_controller.h"
#include "boptgmm/domain/random.h"

namespace boptgmm::testing {

/// What a PointMassEnvironment does: the point moves exactly by v·dt from a
/// start drawn from the episode seed; progress is its x coordinate and
/// success is x >= 1 within the horizon.
struct PointMassTask {
  int horizon = 50;
  /// The start position, drawn from the episode's engine.
  std::function<Eigen::Vector3d(RandomEngine&)> start;
  /// True when a position has left the workspace.
  std::function<bool(const Eigen::Vector3d&)> outside;
};

class PointMassEnvironment final : public Environment {
 public:
  explicit PointMassEnvironment(PointMassTask task) : task_(std::move(task)) {
    info_.name = "point-mass";
    info_.horizon = task_.horizon;
    info_.control_period = std::chrono::duration<double>(0.1);
    info_.success_threshold = 1.0;
    info_.progress_unit = "m";
  }

 private:
  Observation DoReset(std::uint64_t seed) override {
    RandomEngine rng(seed);
    observation_ = Observation{};
    observation_.p_object_ee = task_.start(rng);
    observation_.object_joint = observation_.p_object_ee.x();
    steps_ = 0;
    return observation_;
  }
  // The port calls this only while the episode runs and with a finite
  // command (a non-finite one it refuses itself).
  StepResult DoStep(const Eigen::Vector3d& v) noexcept override {
    ++steps_;
    observation_.p_object_ee += v * info_.control_period.count();
    observation_.object_joint = observation_.p_object_ee.x();
    observation_.time = steps_ * info_.control_period;
    EpisodeStatus status = EpisodeStatus::kRunning;
    if (observation_.object_joint >= info_.success_threshold) {
      status = EpisodeStatus::kSuccess;
    } else if (task_.outside(observation_.p_object_ee)) {
      status = EpisodeStatus::kLeftWorkspace;
    } else if (steps_ >= info_.horizon) {
      status = EpisodeStatus::kHorizon;
    }
    return {observation_, status};
  }
  // The point mass itself never fails (only a refused command does, which
  // the port reports), so the port never asks.
  std::string DoFailureMessage() const override { return "point-mass: no simulation error"; }
  const EnvironmentInfo& DoInfo() const override { return info_; }

  PointMassTask task_;
  EnvironmentInfo info_;
  Observation observation_;
  int steps_ = 0;
};

class PointMassFactory final : public EnvironmentFactory {
 public:
  explicit PointMassFactory(PointMassTask task) : task_(task), prototype_(std::move(task)) {}

 private:
  std::unique_ptr<Environment> DoCreate() const override {
    return std::make_unique<PointMassEnvironment>(task_);
  }
  const EnvironmentInfo& DoInfo() const override { return prototype_.info(); }

  PointMassTask task_;
  PointMassEnvironment prototype_;
};

/// What a RampEnvironment does: its progress joint moves by `rate` per step
/// whatever the command (an opening drawer), from 0; time advances by
/// `period` per step. All numbers binary-exact in the tests, so that step
/// counts follow exactly.
struct RampTask {
  int horizon = 40;
  double period = 0.125;
  double rate = 0.0625;
  /// kSuccess once the joint reaches this, when end_on_success.
  double success_threshold = 0.5;
  /// False: never kSuccess (as MuJoCo's tasks when a sensor judges).
  bool end_on_success = true;
  /// End with kSimulationError at this step (0: never).
  int simulation_error_at = 0;
};

/// What the ramps of one factory did, summed (thread-safe), and hooks a
/// test may set: `on_first_step` runs at the start of an episode's first
/// step, `on_last_step` when the episode ends by a step or is halted (both
/// allocation-free calls of plain function pointers).
struct RampLog {
  std::atomic<int> created{0};
  std::atomic<int> resets{0};
  std::atomic<int> steps{0};
  std::atomic<int> halts{0};
  void (*on_first_step)(void*) = nullptr;
  void (*on_last_step)(void*) = nullptr;
  void* hook_context = nullptr;
};

class RampEnvironment final : public Environment {
 public:
  RampEnvironment(RampTask task, RampLog* log) : task_(task), log_(log) {
    info_.name = "ramp";
    info_.horizon = task_.horizon;
    info_.control_period = std::chrono::duration<double>(task_.period);
    info_.success_threshold = task_.success_threshold;
    info_.progress_unit = "m";
  }

 private:
  void DoHalt() noexcept override {
    log_->halts.fetch_add(1);
    if (log_->on_last_step != nullptr) log_->on_last_step(log_->hook_context);
  }
  Observation DoReset(std::uint64_t seed) override {
    log_->resets.fetch_add(1);
    steps_ = 0;
    observation_ = Observation{};
    observation_.p_object_ee = Eigen::Vector3d(static_cast<double>(seed % 7), 0.0, 0.0);
    return observation_;
  }
  StepResult DoStep(const Eigen::Vector3d& v) noexcept override {
    if (steps_ == 0 && log_->on_first_step != nullptr) log_->on_first_step(log_->hook_context);
    ++steps_;
    log_->steps.fetch_add(1);
    observation_.p_object_ee += v * task_.period;
    observation_.object_joint = steps_ * task_.rate;
    observation_.object_joint_velocity = task_.rate / task_.period;
    observation_.time = std::chrono::duration<double>(steps_ * task_.period);
    EpisodeStatus status = EpisodeStatus::kRunning;
    if (task_.simulation_error_at > 0 && steps_ >= task_.simulation_error_at) {
      status = EpisodeStatus::kSimulationError;
    } else if (task_.end_on_success && observation_.object_joint >= task_.success_threshold) {
      status = EpisodeStatus::kSuccess;
    } else if (steps_ >= task_.horizon) {
      status = EpisodeStatus::kHorizon;
    }
    if (status != EpisodeStatus::kRunning && log_->on_last_step != nullptr) {
      log_->on_last_step(log_->hook_context);
    }
    return {observation_, status};
  }
  std::string DoFailureMessage() const override { return "ramp: diverged (scripted)"; }
  const EnvironmentInfo& DoInfo() const override { return info_; }

  RampTask task_;
  RampLog* log_;
  EnvironmentInfo info_;
  Observation observation_;
  int steps_ = 0;
};

class RampFactory final : public EnvironmentFactory {
 public:
  explicit RampFactory(RampTask task) : task_(task), prototype_(task, &log) {}

  mutable RampLog log;

 private:
  std::unique_ptr<Environment> DoCreate() const override {
    log.created.fetch_add(1);
    return std::make_unique<RampEnvironment>(task_, &log);
  }
  const EnvironmentInfo& DoInfo() const override { return prototype_.info(); }

  RampTask task_;
  RampEnvironment prototype_;
};

/// Commands the same velocity at every step.
class ConstantController final : public EpisodeController {
 public:
  explicit ConstantController(Eigen::Vector3d v) : v_(v) {}

 private:
  void DoBegin(std::uint64_t, const Observation&) override {}
  Eigen::Vector3d DoCommand(const Observation&) noexcept override { return v_; }
  Eigen::Vector3d v_;
};

}  // namespace boptgmm::testing
