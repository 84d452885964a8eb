#include <cmath>
#include <sstream>
#include <string>

#include "boptgmm/application/ports/demo_sink.h"
#include "boptgmm/application/ports/demo_source.h"
#include "boptgmm/application/ports/environment.h"
#include "boptgmm/application/ports/point_source.h"
#include "boptgmm/domain/errors.h"

namespace boptgmm {

namespace {

std::string Precise(double value) {
  std::ostringstream out;
  out.precision(17);
  out << value;
  return out.str();
}

// Out of line and not noexcept, so that the throw below is not inside
// Step's noexcept body (where GCC rejects it under -Werror=terminate); the
// exception leaving Step calls std::terminate, which prints the message.
[[noreturn]] void FailStepWithoutEpisode(const std::string& task) {
  throw InvalidArgument("Environment::Step called before a successful Reset (task '" + task +
                        "')");
}

}  // namespace

bool EnvironmentInfo::IsValid(std::string* error) const {
  const auto fail = [error](const std::string& why) {
    if (error != nullptr) *error = why;
    return false;
  };
  if (name.empty()) return fail("name is empty");
  if (horizon < 1) return fail("horizon must be >= 1 step, got " + std::to_string(horizon));
  if (!(control_period.count() > 0.0) || !std::isfinite(control_period.count())) {
    return fail("control_period must be finite and > 0 s, got " +
                Precise(control_period.count()));
  }
  if (!std::isfinite(success_threshold)) {
    return fail("success_threshold must be finite, got " + Precise(success_threshold));
  }
  if (progress_unit.empty()) return fail("progress_unit is empty");
  if (simulation_substeps < 0) {
    return fail("simulation_substeps must be >= 0, got " + std::to_string(simulation_substeps));
  }
  return true;
}

void Environment::Configure() {
  if (state_ != EnvironmentState::kUnconfigured) return;
  DoConfigure();
  state_ = EnvironmentState::kInactive;
}

void Environment::Activate() {
  Configure();
  if (state_ == EnvironmentState::kActive) return;
  DoActivate();
  state_ = EnvironmentState::kActive;
}

void Environment::Deactivate() noexcept {
  if (state_ != EnvironmentState::kActive) return;
  DoDeactivate();
  if (phase_ == Phase::kRunning) {
    last_.status = EpisodeStatus::kAborted;
    halted_ = true;
    phase_ = Phase::kEnded;
  }
  state_ = EnvironmentState::kInactive;
}

void Environment::Halt() noexcept {
  halt_requested_.store(true, std::memory_order_release);
  DoHalt();
}

Observation Environment::Reset(std::uint64_t episode_seed) {
  // A Reset that throws leaves no episode running.
  phase_ = Phase::kNoEpisode;
  refused_command_ = false;
  halted_ = false;
  halt_requested_.store(false, std::memory_order_release);
  Activate();
  std::string why;
  if (!info().IsValid(&why)) {
    throw InvalidArgument("Environment '" + info().name + "': invalid EnvironmentInfo: " + why);
  }
  const Observation first = DoReset(episode_seed);
  if (first.time.count() != 0.0) {
    throw InvalidArgument("Environment '" + info().name + "': Reset(" +
                          std::to_string(episode_seed) + ") returned an observation at time " +
                          Precise(first.time.count()) + " s, not 0");
  }
  last_ = StepResult{first, EpisodeStatus::kRunning};
  phase_ = Phase::kRunning;
  return first;
}

StepResult Environment::Step(const Eigen::Vector3d& v_object_ee) noexcept {
  if (phase_ == Phase::kNoEpisode) FailStepWithoutEpisode(info().name);
  if (phase_ == Phase::kEnded) return last_;
  if (halt_requested_.load(std::memory_order_acquire)) {
    halted_ = true;
    last_.status = EpisodeStatus::kAborted;
  } else if (!v_object_ee.allFinite()) {
    refused_command_ = true;
    refused_ = v_object_ee;
    last_.status = EpisodeStatus::kSimulationError;
  } else {
    last_ = DoStep(v_object_ee);
  }
  if (last_.status != EpisodeStatus::kRunning) phase_ = Phase::kEnded;
  return last_;
}

std::string Environment::FailureMessage() const {
  if (phase_ != Phase::kEnded) return "";
  if (last_.status != EpisodeStatus::kSimulationError && last_.status != EpisodeStatus::kAborted) {
    return "";
  }
  if (halted_) return "halted (a stop request, a watchdog, or the cell was deactivated)";
  if (refused_command_) {
    return "non-finite velocity command (" + Precise(refused_.x()) + ", " +
           Precise(refused_.y()) + ", " + Precise(refused_.z()) + ") m/s";
  }
  return DoFailureMessage();
}

std::unique_ptr<Environment> EnvironmentFactory::Create(int cell) const {
  if (cell < 0) {
    throw InvalidArgument("EnvironmentFactory::Create: cell must be >= 0, got " +
                          std::to_string(cell));
  }
  std::unique_ptr<Environment> environment = DoCreateForCell(cell);
  if (!environment) {
    throw InvalidArgument("EnvironmentFactory '" + info().name + "' made no environment");
  }
  environment->Activate();
  return environment;
}

std::vector<Demonstration> DemoSource::Load() {
  std::vector<Demonstration> demonstrations = DoLoad();
  // Every adapter would otherwise repeat this check; an empty source is an
  // outside problem (an empty file), not a programming error.
  if (demonstrations.empty()) {
    throw ExternalError(Describe() + ": contains no demonstrations");
  }
  return demonstrations;
}

void DemoSink::Save(const std::vector<Demonstration>& demonstrations) {
  if (demonstrations.empty()) {
    throw InvalidArgument("DemoSink::Save(" + Describe() + "): no demonstrations to save");
  }
  const Demonstration& first = demonstrations.front();
  for (std::size_t i = 0; i < demonstrations.size(); ++i) {
    const Demonstration& demo = demonstrations[i];
    const std::string name = "demonstration " + std::to_string(i);
    if (demo.positions.cols() != first.positions.cols()) {
      throw InvalidArgument("DemoSink::Save: " + name + " has " +
                            std::to_string(demo.positions.cols()) +
                            " position columns, demonstration 0 has " +
                            std::to_string(first.positions.cols()));
    }
    if (demo.times.size() != demo.positions.rows()) {
      throw InvalidArgument("DemoSink::Save: " + name + " has " +
                            std::to_string(demo.times.size()) + " times but " +
                            std::to_string(demo.positions.rows()) + " position rows");
    }
    if (demo.velocities.has_value() != first.velocities.has_value()) {
      throw InvalidArgument("DemoSink::Save: " + name +
                            (demo.velocities ? " has" : " has no") +
                            " velocities but demonstration 0" +
                            (first.velocities ? " has" : " has none"));
    }
    if (demo.velocities && (demo.velocities->rows() != demo.positions.rows() ||
                            demo.velocities->cols() != demo.positions.cols())) {
      throw InvalidArgument("DemoSink::Save: " + name + " velocities are " +
                            std::to_string(demo.velocities->rows()) + "x" +
                            std::to_string(demo.velocities->cols()) + ", positions " +
                            std::to_string(demo.positions.rows()) + "x" +
                            std::to_string(demo.positions.cols()));
    }
  }
  DoSave(demonstrations);
}

Eigen::MatrixXd PointSource::Load(int state_dim) {
  if (state_dim < 1) {
    throw InvalidArgument("PointSource::Load: state_dim must be >= 1, got " +
                          std::to_string(state_dim));
  }
  Eigen::MatrixXd points = DoLoad(state_dim);
  if (points.cols() != state_dim) {
    // An adapter that returns the wrong shape is broken, not its input.
    throw InvalidArgument("PointSource::Load(" + Describe() + "): adapter returned " +
                          std::to_string(points.cols()) + " columns for state_dim " +
                          std::to_string(state_dim));
  }
  return points;
}

}  // namespace boptgmm
