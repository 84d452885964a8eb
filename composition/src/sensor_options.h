#pragma once
// Which success sensor judges the episodes (--sensor none|apriltag|
// apriltag-sim, --sensor-config FILE) of optimize, resume and evaluate, and
// the sensor factory it makes. Like --robot, a run option: not stored with
// the run.

#include <memory>
#include <string>

#include "boptgmm/adapters/mujoco/mujoco_tasks.h"
#include "boptgmm/adapters/vision/apriltag_sensor.h"
#include "boptgmm/application/ports/success_sensor.h"
#include "cli.h"

namespace boptgmm::cli {

/// The sensor options of one command line.
struct SensorChoice {
  enum class Kind { kNone, kAprilTag, kAprilTagSim };
  Kind kind = Kind::kNone;
  /// --sensor-config, empty when not given.
  std::string config_path;
  /// Standard deviation of the rendered frames' pixel noise (grey levels).
  double pixel_noise = 2.0;
  bool enabled() const { return kind != Kind::kNone; }
};

/// --sensor, --sensor-config, --sensor-pixel-noise.
void AddSensorOptions(po::options_description& options);

/// Reads the sensor options. @throws UsageError naming the flag: an unknown
/// sensor, apriltag without --sensor-config, --sensor-config without a sensor.
SensorChoice ReadSensorOptions(const Invocation& in);

/// The worker count with this sensor: a live camera (apriltag) sees one
/// cell, so its episodes run one at a time (1); else `threads` unchanged.
/// @throws UsageError when --threads above 1 or several --robots cells ask
///         for more than the camera can see.
int SensorWorkers(const SensorChoice& sensor, int threads, int robot_cells);

/// The component name: "sensor:apriltag", "sensor:apriltag-sim" (empty for none).
std::string SensorComponent(const SensorChoice& sensor);

/// LoadSensorConfig for a live sensor (--sensor apriltag, sense).
/// @throws SensorConfigError naming the file, also when it has no camera.
AprilTagSensorConfig LoadCameraSensorConfig(const std::string& path);

/// The sensor configuration of `task` on the chosen sensor: the file's for
/// apriltag; for apriltag-sim the rendered scene's tag layout, the task's
/// threshold and rendered-camera rates, or the file when given (every field
/// of it: unset ones take LoadSensorConfig's defaults).
/// @throws SensorConfigError from the file; for apriltag without a camera,
///         or apriltag-sim with tags, measure or axis other than the scene's.
AprilTagSensorConfig SensorConfigFor(const SensorChoice& sensor, const MujocoEnvironmentConfig& task);

/// The sensor factory (null for none). With a sensor the caller must run the
/// environment with end_on_success = false (the sensor decides).
/// @throws SensorConfigError, SensorUnavailable, ExternalError (rendering).
std::unique_ptr<SuccessSensorFactory> MakeSensorFactory(const SensorChoice& sensor,
                                                        const MujocoEnvironmentConfig& task);

}  // namespace boptgmm::cli
