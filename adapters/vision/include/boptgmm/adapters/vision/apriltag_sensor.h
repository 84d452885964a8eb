#pragma once
/// @file
/// The AprilTag success sensor (libapriltag 3.3, tag36h11) behind the
/// SuccessSensor port: the pose of a moving tag (hatch panel, drawer front,
/// door leaf) in the frame of a static tag (the cabinet), its displacement
/// along an axis or its rotation about a hinge axis, median over a window of
/// frames. Frames come from a live camera, a video file or a folder of images
/// (OpenCV), or from a SceneCamera that renders a simulated task.
/// AprilTag and OpenCV stay private to the adapter.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "boptgmm/application/ports/camera.h"
#include "boptgmm/application/ports/success_sensor.h"
#include "boptgmm/domain/errors.h"

namespace boptgmm {

/// A sensor configuration file, or a calibration file, is missing,
/// malformed or inconsistent (the message names the file and the field).
class SensorConfigError : public ExternalError {
 public:
  using ExternalError::ExternalError;
};

/// One tag of the tag36h11 family.
struct TagSpec {
  /// Its id in tag36h11 (0 ≤ id < 587).
  int id = 0;
  /// Edge of the black square (m): AprilTag's "tag size", 8/10 of the
  /// printed tag's width with its white border.
  double size = 0.08;
};

/// What progress measures.
enum class ProgressMeasure {
  /// The moving tag's displacement along `axis` (m).
  kDisplacement,
  /// The moving tag's rotation about `axis` (rad), right-handed.
  kRotation,
};

/// How a tag's pose is estimated from its four corners.
enum class PoseMethod {
  /// apriltag's estimate_tag_pose (homography, then orthogonal iteration
  /// over its two minima).
  kAprilTag,
  /// OpenCV's solvePnP with SOLVEPNP_IPPE_SQUARE on the undistorted corners.
  kIppe,
};

/// Where frames come from.
struct CameraSourceConfig {
  /// "v4l2:/dev/video0" (or "v4l2:0"), "video:PATH", "images:DIR" (files
  /// sorted by name); empty when the frames come from a SceneCamera.
  std::string uri;
  /// Capture size and rate asked of a V4L2 device. A size of 0 × 0 asks
  /// for the calibration's size (a sensor's camera; a device that cannot
  /// give it fails at open), fps 0 for the device's default rate. A
  /// recording must have the calibrated size.
  int width = 0;
  int height = 0;
  double fps = 0.0;
  /// "MJPG" or "YUYV" for a V4L2 device; empty = the device's default.
  std::string fourcc;
  /// Nominal rate of a folder of images (frame time = index / rate).
  double images_fps = 30.0;
  /// How the live sensor replays a recording (video file or folder):
  /// false = as fast as detection goes, no frame dropped; true = at the
  /// recording's own frame times, as a live camera would deliver it, dropping
  /// the frames detection cannot keep up with. A V4L2 device is always live.
  bool paced = false;

  bool IsValid(std::string* error) const;
};

/// apriltag_detector_t's settings that matter here.
struct TagDetectorOptions {
  /// Detect on an image decimated by this factor (≥ 1; corners are refined
  /// on the full image).
  double quad_decimate = 1.0;
  /// Gaussian blur sigma before detection (0 = none).
  double quad_sigma = 0.0;
  bool refine_edges = true;
  /// Bit errors corrected (0–2); more admits false detections.
  int max_hamming = 0;
  /// A detection whose decision margin is below this is ignored.
  double min_decision_margin = 20.0;

  bool IsValid(std::string* error) const;
};

/// Everything the sensor needs. Frames: the static tag's frame is the
/// reference (x right, y down, z into the tag, as apriltag's pose); `axis`
/// is given in it.
struct AprilTagSensorConfig {
  CameraSourceConfig camera;
  /// Intrinsics (from LoadCameraCalibration, or a SceneCamera's).
  CameraIntrinsics intrinsics;
  TagSpec static_tag{0, 0.08};
  TagSpec moving_tag{1, 0.08};
  ProgressMeasure measure = ProgressMeasure::kDisplacement;
  /// Unit axis in the static tag's frame.
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();
  /// Success when the progress at the end reaches this (m or rad).
  double success_threshold = 0.2;
  /// The runner stops a running episode once the progress passes the
  /// threshold by this (m or rad, ≥ 0; SuccessSensorInfo::stop_margin).
  /// LoadSensorConfig makes it 5 % of the threshold when the file omits it.
  double stop_margin = 0.0;
  /// Frames per measurement (median), ≥ 1.
  int window = 5;
  /// See SuccessSensorInfo.
  double grace_seconds = 2.0;
  int sample_every_steps = 1;
  /// A live camera's newest frame older than this makes a sample stale (s).
  double max_frame_age_seconds = 0.5;
  /// IPPE by default: on the same synthetic frames (bopt-gmm-bench tags,
  /// docs/sensing.md) both methods give the same displacement errors, but
  /// IPPE's rotation errors are smaller in the tail (95th percentile 0.17°
  /// vs 0.44° at 1.0–1.5 m in 1280×720, 0.19° vs 0.34° at 0.7–0.9 m in
  /// 640×480), and apriltag's estimator prints to stderr when it finds two
  /// minima.
  PoseMethod pose_method = PoseMethod::kIppe;
  TagDetectorOptions detector;
  /// Plausibility: the tags' centres at most this far apart (m), and each
  /// tag's corner reprojection error at most this (pixels).
  double max_tag_distance = 2.0;
  double max_reprojection_error = 2.0;
  /// Threads detecting frames of a live camera in parallel (each with its
  /// own single-threaded detector: apriltag 3.3's worker pool is not
  /// reliable).
  int detection_threads = 2;

  /// SuccessSensorInfo's unit: "m" for displacement, "rad" for rotation.
  std::string progress_unit() const;
  bool IsValid(std::string* error) const;
};

/// Reads a sensor configuration (JSON; docs/sensing.md gives every field).
/// A relative "calibration" path is taken relative to the file's folder.
/// @throws SensorConfigError naming the file and the field.
AprilTagSensorConfig LoadSensorConfig(const std::string& path);

/// Reads the YAML that OpenCV's calibration writes (camera_matrix,
/// distortion_coefficients, image_width, image_height).
/// @throws SensorConfigError naming the file and the field.
CameraIntrinsics LoadCameraCalibration(const std::string& path);

/// Writes `intrinsics` as that YAML (atomically: a temporary file renamed),
/// with the RMS reprojection error when known (< 0: unknown).
/// @throws SensorConfigError when the file cannot be written.
void SaveCameraCalibration(const std::string& path, const CameraIntrinsics& intrinsics,
                           double rms_reprojection_error);

/// Opens a camera source. @throws SensorUnavailable when it cannot be
/// opened (the message names the uri and why).
std::unique_ptr<CameraSource> OpenCameraSource(const CameraSourceConfig& config);

/// The sensor factory on a live camera, video file or folder
/// (config.camera.uri): capture on one thread, detection on
/// config.detection_threads, Sample reads the newest measured frame.
/// One camera serves every cell: cells() of the robot factory must be ≤ 1.
/// @throws InvalidArgument for an invalid config; SensorUnavailable (at
///         Create) when the camera cannot be opened.
std::unique_ptr<SuccessSensorFactory> MakeAprilTagSensorFactory(
    const AprilTagSensorConfig& config);

/// Makes one SceneCamera per sensor (per worker).
using SceneCameraFactory = std::function<std::unique_ptr<SceneCamera>()>;

/// The sensor factory on rendered frames ("apriltag-sim"): each sample
/// renders the scene at the observation and measures that frame, so the
/// result is a function of the episode alone (bit-identical across runs and
/// thread counts). config.intrinsics is replaced by the camera's own.
/// @throws InvalidArgument for an invalid config.
std::unique_ptr<SuccessSensorFactory> MakeAprilTagSceneSensorFactory(
    const AprilTagSensorConfig& config, SceneCameraFactory cameras);

/// The tag36h11 image of `id` with its white border: 10 × 10 pixels,
/// row-major, 0 = black, 255 = white (the black square is the inner 8 × 8).
/// @throws InvalidArgument for an id outside the family.
std::vector<std::uint8_t> Tag36h11Image(int id);

}  // namespace boptgmm
