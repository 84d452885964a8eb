#include "sensor_options.h"

#include <cmath>
#include <string>

#include "boptgmm/adapters/mujoco/scene_camera.h"

namespace boptgmm::cli {

void AddSensorOptions(po::options_description& options) {
  options.add_options()
      ("sensor", po::value<std::string>()->value_name("S")->default_value("none"),
       "who decides success: none (the environment's own progress joint), apriltag (a camera "
       "and two AprilTags, configured by --sensor-config; docs/sensing.md) or apriltag-sim "
       "(the same sensor on frames rendered from the simulated scene, to rehearse a real run)")
      ("sensor-config", po::value<std::string>()->value_name("FILE"),
       "sensor configuration JSON (camera, calibration, tags, axis, threshold); required with "
       "--sensor apriltag; optional with apriltag-sim, where its tags, measure and axis must be "
       "the rendered scene's and it sets every field (unset ones take a real cell's defaults)")
      ("sensor-pixel-noise", po::value<double>()->value_name("G")->default_value(2.0, "2"),
       "with --sensor apriltag-sim: standard deviation of the rendered frames' pixel noise "
       "(grey levels, 0-50)");
}

SensorChoice ReadSensorOptions(const Invocation& in) {
  SensorChoice sensor;
  const std::string kind = Get<std::string>(in, "sensor");
  if (kind == "none") {
    sensor.kind = SensorChoice::Kind::kNone;
  } else if (kind == "apriltag") {
    sensor.kind = SensorChoice::Kind::kAprilTag;
  } else if (kind == "apriltag-sim") {
    sensor.kind = SensorChoice::Kind::kAprilTagSim;
  } else {
    throw UsageError("--sensor must be none, apriltag or apriltag-sim, got '" + kind + "'");
  }
  if (in.values.count("sensor-config")) sensor.config_path = Get<std::string>(in, "sensor-config");
  if (!sensor.enabled() && !sensor.config_path.empty()) {
    throw UsageError("--sensor-config needs --sensor apriltag or apriltag-sim");
  }
  if (sensor.kind == SensorChoice::Kind::kAprilTag && sensor.config_path.empty()) {
    throw UsageError("--sensor apriltag needs --sensor-config FILE (camera, calibration and tags; "
                     "docs/sensing.md)");
  }
  if (sensor.kind != SensorChoice::Kind::kAprilTagSim && in.values.count("sensor-pixel-noise") &&
      !in.values["sensor-pixel-noise"].defaulted()) {
    throw UsageError("--sensor-pixel-noise needs --sensor apriltag-sim (it is the rendered frames' noise)");
  }
  sensor.pixel_noise = Get<double>(in, "sensor-pixel-noise");
  if (!std::isfinite(sensor.pixel_noise) || sensor.pixel_noise < 0.0 || sensor.pixel_noise > 50.0) {
    throw UsageError("--sensor-pixel-noise must be in [0, 50] grey levels, got " +
                     FormatExact(sensor.pixel_noise));
  }
  return sensor;
}

int SensorWorkers(const SensorChoice& sensor, int threads, int robot_cells) {
  if (sensor.kind != SensorChoice::Kind::kAprilTag) return threads;
  if (robot_cells > 1) {
    throw UsageError("--sensor apriltag has one camera, which sees one robot cell: give one namespace "
                     "in --robots, got " + std::to_string(robot_cells));
  }
  if (robot_cells == 0 && threads != 0 && threads != 1) {
    throw UsageError("--sensor apriltag has one camera, which sees one scene: episodes run one at a "
                     "time, so --threads must be 1 (or 0), got " + std::to_string(threads));
  }
  return 1;
}

std::string SensorComponent(const SensorChoice& sensor) {
  switch (sensor.kind) {
    case SensorChoice::Kind::kNone: return "";
    case SensorChoice::Kind::kAprilTag: return "sensor:apriltag";
    case SensorChoice::Kind::kAprilTagSim: return "sensor:apriltag-sim";
  }
  return "";
}

namespace {

std::string Vector(const Eigen::Vector3d& v) {
  return "(" + FormatExact(v.x()) + ", " + FormatExact(v.y()) + ", " + FormatExact(v.z()) + ")";
}

// A file given with apriltag-sim must describe the tags the scene shows:
// other sizes scale every measurement (a wrong verdict, not an invalid
// one), another measure or axis measures something else.
void CheckMatchesScene(const AprilTagSensorConfig& config, const std::string& path, const std::string& task) {
  const SceneTagLayout layout = DefaultSceneTagLayout(task);
  const auto refuse = [&](const std::string& field, const std::string& file_value, const std::string& scene_value) {
    throw SensorConfigError("sensor config '" + path + "': " + field + " is " + file_value + ", but the " + task +
                            " scene that --sensor apriltag-sim renders has " + scene_value +
                            " (docs/tasks.md, Tags); leave --sensor-config out to use the scene's own");
  };
  if (config.static_tag.id != layout.static_tag_id) {
    refuse("static_tag.id", std::to_string(config.static_tag.id), std::to_string(layout.static_tag_id));
  }
  if (config.moving_tag.id != layout.moving_tag_id) {
    refuse("moving_tag.id", std::to_string(config.moving_tag.id), std::to_string(layout.moving_tag_id));
  }
  const auto same_size = [](double a, double b) { return std::abs(a - b) <= 1e-9 * b; };
  if (!same_size(config.static_tag.size, layout.static_tag_size)) {
    refuse("static_tag.size", FormatExact(config.static_tag.size) + " m", FormatExact(layout.static_tag_size) + " m");
  }
  if (!same_size(config.moving_tag.size, layout.moving_tag_size)) {
    refuse("moving_tag.size", FormatExact(config.moving_tag.size) + " m", FormatExact(layout.moving_tag_size) + " m");
  }
  const bool rotation = config.measure == ProgressMeasure::kRotation;
  if (rotation != layout.rotation) {
    refuse("measure", rotation ? "\"rotation\"" : "\"displacement\"",
           layout.rotation ? "a hinge (\"rotation\")" : "a slide (\"displacement\")");
  }
  if (!(config.axis.normalized().dot(layout.axis_in_static_tag) > 1.0 - 1e-9)) {
    refuse("axis", Vector(config.axis.normalized()), Vector(layout.axis_in_static_tag) + " in the static tag's frame");
  }
}

}  // namespace

AprilTagSensorConfig LoadCameraSensorConfig(const std::string& path) {
  AprilTagSensorConfig config = LoadSensorConfig(path);
  if (config.camera.uri.empty()) {
    throw SensorConfigError("sensor config '" + path + "': no \"camera\": a live sensor needs \"camera\" "
                            "(its uri) and \"calibration\" (docs/sensing.md, Configuration file); a "
                            "config without them serves only --sensor apriltag-sim");
  }
  return config;
}

AprilTagSensorConfig SensorConfigFor(const SensorChoice& sensor, const MujocoEnvironmentConfig& task) {
  if (sensor.kind == SensorChoice::Kind::kAprilTag) return LoadCameraSensorConfig(sensor.config_path);
  AprilTagSensorConfig config;
  if (!sensor.config_path.empty()) {
    config = LoadSensorConfig(sensor.config_path);
    CheckMatchesScene(config, sensor.config_path, task.task.name);
  } else {
    const SceneTagLayout layout = DefaultSceneTagLayout(task.task.name);
    config.static_tag = {.id = layout.static_tag_id, .size = layout.static_tag_size};
    config.moving_tag = {.id = layout.moving_tag_id, .size = layout.moving_tag_size};
    config.measure = layout.rotation ? ProgressMeasure::kRotation : ProgressMeasure::kDisplacement;
    config.axis = layout.axis_in_static_tag;
    config.success_threshold = task.task.success_threshold;
    // As a configuration file's default: stop 5 % past the threshold.
    config.stop_margin = 0.05 * task.task.success_threshold;
    // A rendered frame costs a render and a detection: sample at 10 Hz of
    // the 30 Hz control loop, and take the median of three frames.
    config.window = 3;
    config.sample_every_steps = 3;
    // Quads found on the half-size image, corners refined on the full one:
    // detection 4x faster (docs/performance.md); the rehearsal's agreement
    // figures (docs/sensing.md) are measured with it.
    config.detector.quad_decimate = 2.0;
    // A blind stretch is waited out for the whole episode: the simulated
    // finger hides a tag for seconds on some approaches, and a simulated
    // episode run again repeats exactly, so aborting it would only stop the
    // run at the same episode. Start and Finish must still see both tags.
    // A --sensor-config file rehearses a real cell's grace period.
    config.grace_seconds = task.controller.horizon / task.controller.control_rate_hz;
  }
  config.camera = {};
  return config;
}

std::unique_ptr<SuccessSensorFactory> MakeSensorFactory(const SensorChoice& sensor,
                                                        const MujocoEnvironmentConfig& task) {
  if (!sensor.enabled()) return nullptr;
  AprilTagSensorConfig config = SensorConfigFor(sensor, task);
  if (sensor.kind == SensorChoice::Kind::kAprilTag) return MakeAprilTagSensorFactory(config);
  MujocoSceneCameraConfig camera;
  camera.environment = task;
  camera.pixel_noise = sensor.pixel_noise;
  // The scene shows its own tags (a config naming others was refused in
  // SensorConfigFor).
  const SceneTagLayout layout = DefaultSceneTagLayout(task.task.name);
  camera.static_tag_image = Tag36h11Image(layout.static_tag_id);
  camera.moving_tag_image = Tag36h11Image(layout.moving_tag_id);
  return MakeAprilTagSceneSensorFactory(
      config, [camera] { return MakeMujocoSceneCamera(camera); });
}

}  // namespace boptgmm::cli
