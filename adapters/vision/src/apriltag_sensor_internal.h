#pragma once
// Internals of the AprilTag sensors that tests and the sensor config reader
// need: the live sensor's frame counts, and the config check that leaves out
// the intrinsics (a scene camera brings its own).

#include <cstdint>
#include <string>

#include "boptgmm/adapters/vision/apriltag_sensor.h"
#include "boptgmm/application/ports/success_sensor.h"

namespace boptgmm::vision {

// What the live sensor's threads have done since it was made.
struct LiveSensorCounts {
  // Frames read from the source, measured by the detection threads, and
  // dropped because detection was busy (captured = measured + dropped + the
  // frames in flight).
  std::int64_t captured = 0;
  std::int64_t measured = 0;
  std::int64_t dropped = 0;
  // The recording has ended (never for a V4L2 device).
  bool source_ended = false;
};

// The counts of a sensor made by MakeAprilTagSensorFactory.
// @throws InvalidArgument for any other sensor.
LiveSensorCounts CountsOf(const SuccessSensor& sensor);

// AprilTagSensorConfig::IsValid with config.intrinsics replaced by a valid
// stand-in camera: the check for a sensor whose camera is not known yet.
bool IsValidApartFromIntrinsics(const AprilTagSensorConfig& config, std::string* error);

}  // namespace boptgmm::vision
