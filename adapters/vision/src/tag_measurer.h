#pragma once
// The per-frame core of the AprilTag sensor: detection (one single-threaded
// apriltag detector per instance), pose of the configured tags, the moving
// tag's pose in the static tag's frame and its plausibility. One instance
// per thread; buffers are reused from frame to frame.

#include <memory>

#include <Eigen/Core>

#include "boptgmm/adapters/vision/apriltag_sensor.h"
#include "boptgmm/adapters/vision/sensor_tools.h"
#include "boptgmm/application/ports/camera.h"

namespace boptgmm::vision {

class TagMeasurer {
 public:
  // refine_corners: refit apriltag's corners from sub-pixel edge points
  // (the default; false = apriltag's own corners, for comparisons).
  // @throws InvalidArgument when config is not valid.
  explicit TagMeasurer(const AprilTagSensorConfig& config, bool refine_corners = true);
  ~TagMeasurer();
  TagMeasurer(const TagMeasurer&) = delete;
  TagMeasurer& operator=(const TagMeasurer&) = delete;

  // Measures `frame` into *report (every field set; report->tags reused).
  // A frame of another size than the intrinsics' gives kWrongFrameSize.
  // Never throws for any frame content.
  void Measure(const CameraFrame& frame, FrameReport* report);

 private:
  struct Detector;
  AprilTagSensorConfig config_;
  bool refine_corners_ = true;
  std::unique_ptr<Detector> detector_;
};

// The moving tag's coordinate for a relative pose: p·axis (displacement), or
// the signed twist angle about `axis` of R (rotation).
double ProgressCoordinate(const AprilTagSensorConfig& config, const Eigen::Matrix3d& R_static_moving,
                          const Eigen::Vector3d& p_static_moving);

// Progress from a reference relative pose to the current one:
// (p − p_ref)·axis, or the twist angle about axis of R·R_refᵀ.
double ProgressBetween(const AprilTagSensorConfig& config, const Eigen::Matrix3d& R_reference,
                       const Eigen::Vector3d& p_reference, const Eigen::Matrix3d& R_now,
                       const Eigen::Vector3d& p_now);

}  // namespace boptgmm::vision
