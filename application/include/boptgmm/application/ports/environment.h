#pragma once
/// @file
/// The port through which a skill is executed: a simulated or real task that
/// takes an end-effector velocity per control period and reports what it sees.
///
/// The same port is implemented by the MuJoCo simulation and, later, by real
/// robots; it speaks domain types only (Eigen vectors, std::chrono durations).

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include <Eigen/Core>

namespace boptgmm {

/// What the task reports after a reset and after every control period.
struct Observation {
  /// End-effector position in the object frame (metres): the policy's state s.
  Eigen::Vector3d p_object_ee = Eigen::Vector3d::Zero();
  /// End-effector position in the world frame (metres).
  Eigen::Vector3d p_world_ee = Eigen::Vector3d::Zero();
  /// Force measured at the wrist (N), world axes.
  Eigen::Vector3d f_world_wrist = Eigen::Vector3d::Zero();
  /// Torque measured at the wrist (N·m), world axes.
  Eigen::Vector3d tau_world_wrist = Eigen::Vector3d::Zero();
  /// The task's progress joint (hatch/drawer slide in m, door hinge in rad),
  /// 0 when closed; success is progress >= the task's threshold.
  double object_joint = 0.0;
  /// Its velocity (m/s or rad/s).
  double object_joint_velocity = 0.0;
  /// A second object joint when the task has one (the door handle, rad),
  /// otherwise 0.
  double auxiliary_joint = 0.0;
  /// Time since the reset.
  std::chrono::duration<double> time{0.0};
};

/// Where an episode stands after a step. Every value except kRunning ends it.
enum class EpisodeStatus {
  kRunning,
  /// The progress joint reached the task's threshold.
  kSuccess,
  /// The step budget ran out.
  kHorizon,
  /// The end effector left the workspace box.
  kLeftWorkspace,
  /// The simulation diverged or the device failed (not the policy's fault:
  /// an optimiser must not count it as a policy failure).
  kSimulationError,
};

/// "running", "success", "horizon", "left_workspace", "simulation_error".
std::string_view ToString(EpisodeStatus status);

/// The result of one control period.
struct StepResult {
  Observation observation;
  EpisodeStatus status = EpisodeStatus::kRunning;
};

/// Static facts about a task, the same for every episode.
struct EnvironmentInfo {
  /// Task name, e.g. "hatch".
  std::string name;
  /// Control steps per episode before kHorizon.
  int horizon = 600;
  /// Duration of one control period (1/30 s by default).
  std::chrono::duration<double> control_period{1.0 / 30.0};
  /// Progress needed for success (m or rad) and its unit ("m" or "rad").
  double success_threshold = 0.0;
  std::string progress_unit;
  /// Physics steps per control period of a simulated task (from the model's
  /// timestep); 0 for a real device, which has none.
  int simulation_substeps = 0;

  /// True when the facts are usable: a name, horizon >= 1, a finite
  /// control period > 0, a finite threshold, a unit and substeps >= 0;
  /// otherwise writes which field is wrong, with its value, into *error.
  bool IsValid(std::string* error) const;
};

/// One episode at a time of one task. Not copyable or movable; one instance
/// per thread (instances made by the same factory may run concurrently).
///
/// The public methods keep the promises below for every implementation
/// (tests/contracts/environment_contract.h checks them): Step runs DoStep
/// only between a Reset and the end of its episode and only with a finite
/// command, so implementations need not guard against anything else.
class Environment {
 public:
  virtual ~Environment() = default;
  Environment(const Environment&) = delete;
  Environment& operator=(const Environment&) = delete;
  Environment(Environment&&) = delete;
  Environment& operator=(Environment&&) = delete;

  /// Starts a new episode whose randomisation (object pose, start pose) is a
  /// function of `episode_seed` alone, and returns the first observation
  /// (time 0). Not real-time: it may allocate.
  /// @throws ExternalError (a subclass) when the task cannot be reset; no
  ///         episode is running afterwards (Step before the next successful
  ///         Reset is the programming error below).
  /// @throws InvalidArgument when the implementation breaks the port: its
  ///         info() is not valid (EnvironmentInfo::IsValid) or the first
  ///         observation's time is not 0.
  Observation Reset(std::uint64_t episode_seed);

  /// Commands the end-effector velocity `v_object_ee` (m/s, object frame) for
  /// one control period and returns what the task then reports; the
  /// observation's time advances by info().control_period. Real-time safe:
  /// no allocation, never throws. A non-finite command ends the episode with
  /// kSimulationError (FailureMessage names the command). Once an episode has
  /// ended, further steps change nothing and return its final observation
  /// and status. An idle episode ends with kHorizon after exactly
  /// info().horizon steps.
  ///
  /// Precondition: a Reset succeeded. Stepping without one is a programming
  /// error that cannot be reported by value or exception here: it calls
  /// std::terminate, after the message "Environment::Step called before a
  /// successful Reset".
  StepResult Step(const Eigen::Vector3d& v_object_ee) noexcept;

  /// Why the last episode ended with kSimulationError; empty when it did not
  /// (or no episode ran).
  std::string FailureMessage() const;

  const EnvironmentInfo& info() const { return DoInfo(); }

 protected:
  Environment() = default;

 private:
  // Where the current episode stands, as the port sees it.
  enum class Phase { kNoEpisode, kRunning, kEnded };

  // Called only by Reset.
  virtual Observation DoReset(std::uint64_t episode_seed) = 0;
  // Called only while an episode runs (after a successful DoReset, until a
  // result other than kRunning), with a finite command.
  virtual StepResult DoStep(const Eigen::Vector3d& v_object_ee) noexcept = 0;
  // Called only when the episode ended with kSimulationError that DoStep
  // reported; must then say why (non-empty).
  virtual std::string DoFailureMessage() const = 0;
  virtual const EnvironmentInfo& DoInfo() const = 0;

  Phase phase_ = Phase::kNoEpisode;
  StepResult last_;  // the latest result (the final one once the episode ended)
  // The command the port refused, when a non-finite one ended the episode.
  bool refused_command_ = false;
  Eigen::Vector3d refused_ = Eigen::Vector3d::Zero();
};

/// Makes environments of one task, one per worker thread. Thread-safe: Create
/// may be called from several threads at once.
class EnvironmentFactory {
 public:
  virtual ~EnvironmentFactory() = default;
  EnvironmentFactory(const EnvironmentFactory&) = delete;
  EnvironmentFactory& operator=(const EnvironmentFactory&) = delete;
  EnvironmentFactory(EnvironmentFactory&&) = delete;
  EnvironmentFactory& operator=(EnvironmentFactory&&) = delete;

  /// A fresh environment.
  /// @throws ExternalError (a subclass) when it cannot be made.
  std::unique_ptr<Environment> Create() const { return DoCreate(); }

  const EnvironmentInfo& info() const { return DoInfo(); }

 protected:
  EnvironmentFactory() = default;

 private:
  virtual std::unique_ptr<Environment> DoCreate() const = 0;
  virtual const EnvironmentInfo& DoInfo() const = 0;
};

}  // namespace boptgmm
