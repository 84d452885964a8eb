#pragma once
/// @file
/// The MuJoCo simulation of the paper's three tasks (sliding hatch, drawer,
/// door) behind the Environment port, and a scripted demonstrator per task.
/// MuJoCo itself stays private to the adapter.

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "boptgmm/application/ports/environment.h"
#include "boptgmm/application/ports/episode_controller.h"
#include "boptgmm/domain/errors.h"

namespace boptgmm {

/// A model file is missing, malformed or lacks a name the adapter needs.
class SimulationModelError : public ExternalError {
 public:
  using ExternalError::ExternalError;
};

/// A closed interval sampled uniformly; low == high gives a constant.
struct UniformRange {
  double low = 0.0;
  double high = 0.0;
};

/// Everything that defines one task: its model, randomisation and success
/// test. Frames: "world" has z up with the robot base at the origin; the
/// "object" frame is the pose of the model's `object` mocap body.
struct MujocoTaskParameters {
  /// "hatch", "drawer" or "door".
  std::string name;
  /// MJCF file name inside the adapter's model directory, e.g. "hatch.xml".
  std::string model_file;
  /// Success when the model's `object_joint` reaches this (m or rad).
  double success_threshold = 0.15;
  /// "m" or "rad".
  std::string progress_unit = "m";
  /// Object frame position (world, m) and yaw about world z (rad), per episode.
  UniformRange object_x;
  UniformRange object_y;
  double object_z = 0.2;
  UniformRange object_yaw;
  /// End-effector start position (world, m), per episode.
  UniformRange start_x;
  UniformRange start_y;
  UniformRange start_z;
  /// The workspace box in the object frame (m): leaving it fails the episode.
  Eigen::Vector3d workspace_low = Eigen::Vector3d::Constant(-0.5);
  Eigen::Vector3d workspace_high = Eigen::Vector3d::Constant(0.5);
  /// Door latch: the hinge is held at 0 by a stiff spring while the model's
  /// `handle_joint` is below latch_release (rad) and the hinge below
  /// latch_hold_angle (rad).
  bool has_latch = false;
  double latch_release = 0.3;
  double latch_hold_angle = 0.05;
  double latch_stiffness = 1000.0;  ///< N·m/rad
  double latch_damping = 10.0;      ///< N·m·s/rad

  /// True when every range is ordered and finite, the threshold positive and
  /// the workspace non-empty; otherwise false with a message in *error.
  bool IsValid(std::string* error) const;
};

/// The names DefaultTaskParameters knows: {"hatch", "drawer", "door"}.
std::vector<std::string> MujocoTaskNames();

/// The calibrated parameters of a task (docs/tasks.md lists them).
/// @throws InvalidArgument for an unknown name (the message lists the known ones).
MujocoTaskParameters DefaultTaskParameters(std::string_view task_name);

/// How commanded velocities become motion.
struct MujocoControllerParameters {
  /// Control steps per episode.
  int horizon = 600;
  /// Control rate (Hz); the model's timestep must divide the period.
  double control_rate_hz = 30.0;
  /// Commanded speeds above this are scaled down to it (m/s).
  double max_speed = 0.25;
  /// The position target integrates the command and is kept within this
  /// distance of the end effector (m), which bounds contact forces.
  double max_lead = 0.02;

  bool IsValid(std::string* error) const;
};

/// Configuration of a MuJoCo environment factory.
struct MujocoEnvironmentConfig {
  MujocoTaskParameters task = DefaultTaskParameters("hatch");
  MujocoControllerParameters controller;
  /// The MJCF file to load; empty means task.model_file in the model
  /// directory shipped with the adapter.
  std::string model_path;
  /// End the episode with kSuccess once the progress joint reaches the
  /// threshold. False lets it run on to the horizon (or until the runner
  /// stops it), as on a real cell where a success sensor decides.
  bool end_on_success = true;
};

/// The directory of the shipped models (compiled in).
std::string MujocoModelDirectory();

/// Loads the model once and returns a factory whose environments share it
/// (one mjData each). Installs MuJoCo error/warning handlers that turn
/// MuJoCo errors into values: a diverging episode ends with kSimulationError.
/// @throws InvalidArgument for invalid parameters.
/// @throws SimulationModelError when the file is missing or malformed, lacks
///         a required element (`object` mocap body, `object_joint`, ee_x/y/z
///         joints and actuators, wrist_force/wrist_torque sensors, and
///         `handle_joint` for a latched task), or its timestep does not divide
///         the control period.
std::unique_ptr<EnvironmentFactory> MakeMujocoEnvironmentFactory(
    const MujocoEnvironmentConfig& config);

/// How the scripted demonstrator imitates a teleoperator.
struct ScriptedDemonstratorOptions {
  /// Cruise speed, drawn per episode (m/s).
  UniformRange speed{0.06, 0.10};
  /// Per-episode offset of every waypoint, uniform in ±this per axis (m).
  double waypoint_jitter = 0.003;
  /// Standard deviation of the velocity jitter (m/s), an Ornstein–Uhlenbeck
  /// process with the correlation time below (s).
  double velocity_noise = 0.008;
  double noise_correlation_time = 0.3;
  /// Time constant of the operator's smoothing of the command (s), drawn
  /// per episode.
  UniformRange smoothing_time{0.15, 0.35};
  /// Control period (s) the demonstrator assumes for its filters.
  double control_period = 1.0 / 30.0;
  /// Gain (1/s) of the approach to the first waypoint: the operator moves at
  /// the cruise speed, and at gain × distance once closer than speed / gain
  /// (> 0). Later moves use 2.5 / s.
  double approach_gain = 2.5;
};

/// The calibrated operator of a task (docs/tasks.md): the velocity noise
/// differs per task, so that a GMM fitted to 10 demonstrations leaves room for
/// improvement while the demonstrator itself still succeeds >= 95 % of the time.
/// @throws InvalidArgument for an unknown task name.
ScriptedDemonstratorOptions DefaultDemonstratorOptions(std::string_view task_name);

/// A scripted teleoperator for `task` ("hatch", "drawer" or "door", with the
/// geometry of the shipped models): waypoints in the object frame, chosen
/// from the observation with task knowledge, human-like jitter from the
/// episode seed.
/// @throws InvalidArgument for an unknown task name or invalid options.
std::unique_ptr<EpisodeController> MakeScriptedDemonstrator(
    const MujocoTaskParameters& task, const ScriptedDemonstratorOptions& options);

/// The same with DefaultDemonstratorOptions(task.name).
std::unique_ptr<EpisodeController> MakeScriptedDemonstrator(const MujocoTaskParameters& task);

}  // namespace boptgmm
