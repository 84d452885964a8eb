#pragma once
/// @file
/// The port through which a skill is executed: a simulated or real task that
/// takes an end-effector velocity per control period and reports what it sees.
///
/// The same port is implemented by the MuJoCo simulation and by real robots
/// (over DDS); it speaks domain types only (Eigen vectors, std::chrono
/// durations). Its lifecycle follows ros2_control's hardware interfaces:
/// configure (connect and check), activate, episodes, deactivate, and a
/// Halt() that any thread may call.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "boptgmm/domain/errors.h"

namespace boptgmm {

/// The device behind an environment cannot be reached or refuses now: a
/// robot gone or restarting, faulted, not answering a reset. A person (or
/// the device itself) may fix it, so once a cell has been connected in a
/// run, the episode runner treats such an error from Create or Reset as one
/// more aborted attempt and asks the operator, instead of ending the run.
class EnvironmentUnavailable : public ExternalError {
 public:
  using ExternalError::ExternalError;
};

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
  /// The episode ended for a reason outside the policy and outside the
  /// task: the robot was lost or faulted, it was halted (a stop request, a
  /// watchdog), an operator aborted it, or the success sensor could not see.
  /// Such an episode is stored with its reason, never counted as a success
  /// or a failure, never told to an optimiser, and run again with the same
  /// episode seed.
  kAborted,
};

/// "running", "success", "horizon", "left_workspace", "simulation_error",
/// "aborted".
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
  /// A person resets the scene before every episode (a real cell: close the
  /// drawer); the episode runner asks the operator first.
  bool scene_reset_by_operator = false;
  /// A stop request halts a running episode at once, which then ends as
  /// kAborted (a real robot must not finish an episode after Ctrl-C); when
  /// false, running episodes finish first (a simulation, where they are
  /// short and free).
  bool halt_on_stop = false;

  /// True when the facts are usable: a name, horizon >= 1, a finite
  /// control period > 0, a finite threshold, a unit and substeps >= 0;
  /// otherwise writes which field is wrong, with its value, into *error.
  bool IsValid(std::string* error) const;
};

/// Where an environment stands in its lifecycle.
enum class EnvironmentState {
  /// Made, not connected.
  kUnconfigured,
  /// Connected and checked (the device answers, its parameters match);
  /// commands nothing.
  kInactive,
  /// Ready for episodes.
  kActive,
};

/// One episode at a time of one task. Not copyable or movable; one instance
/// per thread (instances made by the same factory may run concurrently).
///
/// Lifecycle: Configure → Activate → (Reset, Step…)* → Deactivate. An
/// EnvironmentFactory hands out environments already active; Reset
/// configures and activates one that is not. Halt may be called from any
/// thread at any time.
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

  /// Connects to the task and checks it (a robot answers within its timeout
  /// and reports the task, rate and horizon this side expects). Does nothing
  /// when already configured. Not real-time.
  /// @throws ExternalError (a subclass) naming what was looked for where;
  ///         the environment stays unconfigured.
  void Configure();

  /// Makes a configured environment ready for episodes (configuring it
  /// first when needed). Does nothing when already active.
  /// @throws ExternalError as Configure, or when the device refuses.
  void Activate();

  /// Commands zero velocity and stops taking episodes; a running episode
  /// ends as kAborted. Does nothing unless active. Never throws.
  void Deactivate() noexcept;

  /// Commands zero velocity at once and ends the running episode as
  /// kAborted at its next Step (FailureMessage says it was halted, unless
  /// the implementation knows better). Thread-safe (any thread, also while
  /// Step runs), returns promptly and never throws; not for signal handlers
  /// (a device's write may take a lock). A Halt with no episode running
  /// affects nothing after the next Reset.
  void Halt() noexcept;

  EnvironmentState state() const { return state_; }

  /// Starts a new episode whose randomisation (object pose, start pose) is a
  /// function of `episode_seed` alone, and returns the first observation
  /// (time 0). Not real-time: it may allocate, and on a real device it may
  /// take seconds (the arm moves to the seed's start pose).
  /// @throws ExternalError (a subclass) when the task cannot be reset; no
  ///         episode is running afterwards (Step before the next successful
  ///         Reset is the programming error below).
  /// @throws InvalidArgument when the implementation breaks the port: its
  ///         info() is not valid (EnvironmentInfo::IsValid) or the first
  ///         observation's time is not 0.
  Observation Reset(std::uint64_t episode_seed);

  /// Commands the end-effector velocity `v_object_ee` (m/s, object frame) for
  /// one control period and returns what the task then reports; the
  /// observation's time advances by info().control_period (on a real device:
  /// by the robot's stamps, about one period). Real-time safe: no
  /// allocation, never throws. A non-finite command ends the episode with
  /// kSimulationError (FailureMessage names the command); after Halt it ends
  /// with kAborted without commanding anything. Once an episode has
  /// ended, further steps change nothing and return its final observation
  /// and status. An idle episode ends with kHorizon after exactly
  /// info().horizon steps.
  ///
  /// Precondition: a Reset succeeded. Stepping without one is a programming
  /// error that cannot be reported by value or exception here: it calls
  /// std::terminate, after the message "Environment::Step called before a
  /// successful Reset".
  StepResult Step(const Eigen::Vector3d& v_object_ee) noexcept;

  /// Why the last episode ended with kSimulationError or kAborted; empty
  /// when it ended otherwise (or no episode ran).
  std::string FailureMessage() const;

  const EnvironmentInfo& info() const { return DoInfo(); }

 protected:
  Environment() = default;

 private:
  // Where the current episode stands, as the port sees it.
  enum class Phase { kNoEpisode, kRunning, kEnded };

  // Called only by Configure / Activate / Deactivate, in that lifecycle
  // order (DoDeactivate commands zero velocity itself); the defaults (a
  // simulation) do nothing.
  virtual void DoConfigure() {}
  virtual void DoActivate() {}
  virtual void DoDeactivate() noexcept {}
  // Called by Halt from any thread, possibly while DoStep runs: must command
  // zero velocity at once and make a blocked DoStep return. The default does nothing
  // (a simulation moves only inside DoStep).
  virtual void DoHalt() noexcept {}
  // Called only by Reset, on an active environment.
  virtual Observation DoReset(std::uint64_t episode_seed) = 0;
  // Called only while an episode runs (after a successful DoReset, until a
  // result other than kRunning), with a finite command.
  virtual StepResult DoStep(const Eigen::Vector3d& v_object_ee) noexcept = 0;
  // Called only when the episode ended with kSimulationError or kAborted
  // that DoStep reported; must then say why (non-empty).
  virtual std::string DoFailureMessage() const = 0;
  virtual const EnvironmentInfo& DoInfo() const = 0;

  EnvironmentState state_ = EnvironmentState::kUnconfigured;
  Phase phase_ = Phase::kNoEpisode;
  // Set by Halt (any thread), cleared by Reset.
  std::atomic<bool> halt_requested_{false};
  // The running episode ended because of Halt (or Deactivate).
  bool halted_ = false;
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

  /// A fresh environment, configured and active.
  /// @throws ExternalError (a subclass) when it cannot be made, configured
  ///         or activated.
  std::unique_ptr<Environment> Create() const { return Create(0); }

  /// The environment of `cell` (0 ≤ cell): a factory of several robot cells
  /// serves cell % cells(); one of a simulation ignores it. Configured and
  /// active. @throws as Create().
  std::unique_ptr<Environment> Create(int cell) const;

  /// How many distinct cells (robots) the factory serves; 0 when any number
  /// of environments may run at once (a simulation).
  int cells() const { return DoCells(); }

  /// The name of `cell` for messages ("robot ns1"); empty for a simulation.
  std::string CellName(int cell) const { return DoCellName(cell); }

  const EnvironmentInfo& info() const { return DoInfo(); }

 protected:
  EnvironmentFactory() = default;

 private:
  // Called only by Create, with cell >= 0. The default ignores the cell.
  virtual std::unique_ptr<Environment> DoCreateForCell(int /*cell*/) const { return DoCreate(); }
  virtual std::unique_ptr<Environment> DoCreate() const = 0;
  virtual int DoCells() const { return 0; }
  virtual std::string DoCellName(int /*cell*/) const { return ""; }
  virtual const EnvironmentInfo& DoInfo() const = 0;
};

}  // namespace boptgmm
