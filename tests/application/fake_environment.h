#pragma once
// A point-mass task behind the Environment port and a constant controller,
// for use-case tests that need episodes without a simulator.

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
