#pragma once
/// @file
/// Tools for a lab setting up a camera: a monitor that shows, frame by
/// frame, what the AprilTag sensor sees (`bopt-gmm sense`), annotated frames
/// for a person to look at, and camera calibration from chessboard images
/// (`bopt-gmm calibrate-camera`). OpenCV and AprilTag stay private.

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "boptgmm/adapters/vision/apriltag_sensor.h"
#include "boptgmm/application/ports/camera.h"
#include "boptgmm/application/ports/success_sensor.h"

namespace boptgmm {

/// One detected tag of one frame.
struct TagSighting {
  int id = 0;
  /// Corners in pixels (distorted image; OpenCV's convention, the centre of
  /// pixel (c, r) at (c, r), as the intrinsics: apriltag's own are ½ px
  /// off), refined to sub-pixel edges, in apriltag's order: counter-clockwise
  /// from the bottom left of the tag as printed.
  std::array<Eigen::Vector2d, 4> corners{};
  double decision_margin = 0.0;
  int hamming = 0;
  /// Whether a pose was estimated (only for the configured tags), the pose
  /// of the tag in the camera frame (m), and its corner reprojection error
  /// (pixels).
  bool has_pose = false;
  Eigen::Matrix3d R_camera_tag = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_camera_tag = Eigen::Vector3d::Zero();
  double reprojection_error = 0.0;
};

/// What the sensor made of one frame.
struct FrameReport {
  std::int64_t sequence = 0;
  double time = 0.0;
  /// The frame's size (pixels), as the camera delivered it.
  int width = 0;
  int height = 0;
  /// kNone when both tags gave a plausible relative pose.
  SensingProblem problem = SensingProblem::kNoFrame;
  /// The moving tag's coordinate in the static tag's frame: its position
  /// along the axis (m) or its rotation about it (rad) from the static tag's
  /// orientation. Differences of it are progress.
  double coordinate = 0.0;
  /// The relative pose itself (valid when problem == kNone).
  Eigen::Matrix3d R_static_moving = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_static_moving = Eigen::Vector3d::Zero();
  /// Every tag36h11 detection above the decision margin.
  std::vector<TagSighting> tags;
  /// Wall time of detection and pose estimation (ms).
  double detection_ms = 0.0;
};

/// Reads frames from config.camera, measures each, and can save the last one
/// annotated. Not copyable or movable.
class SensorMonitor {
 public:
  /// @throws InvalidArgument for an invalid config; SensorUnavailable when
  ///         the camera cannot be opened.
  explicit SensorMonitor(const AprilTagSensorConfig& config);
  ~SensorMonitor();
  SensorMonitor(const SensorMonitor&) = delete;
  SensorMonitor& operator=(const SensorMonitor&) = delete;
  SensorMonitor(SensorMonitor&&) = delete;
  SensorMonitor& operator=(SensorMonitor&&) = delete;

  /// Reads and measures the next frame; false at the end of a recording.
  /// @throws SensorUnavailable when the camera fails.
  bool Next(FrameReport* report);

  /// The progress (m or rad) of `frame` from `reference`, both valid
  /// reports: the displacement along the axis, or the rotation about it of
  /// the relative pose between them, in (−π, π] — as the sensor measures it,
  /// so a rotation that crosses ±π between the two is small, not ≈ 2π.
  double Progress(const FrameReport& reference, const FrameReport& frame) const;

  /// Writes the last frame (PNG or JPEG by the extension) in colour with
  /// every tag's outline and id, the configured tags' axes, and a caption
  /// with the coordinate, the progress from `reference` (none when null or
  /// not valid) and the problem.
  /// @throws SensorConfigError when the file cannot be written; InvalidArgument
  ///         before the first frame.
  void SaveAnnotated(const std::string& path, const FrameReport* reference) const;

  std::string DescribeSource() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// The chessboard a calibration looks for.
struct ChessboardOptions {
  /// Bounds IsValid enforces: a printed board with more than 100 inner
  /// corners a side is not something findChessboardCorners can resolve in a
  /// camera image, and a bigger count would only allocate a huge board.
  static constexpr int kMinInnerCorners = 2;
  static constexpr int kMaxInnerCorners = 100;
  /// A square's edge is a physical length: above 0, at most 1 m.
  static constexpr double kMaxSquareSize = 1.0;

  /// Inner corners per row and per column, each in [2, 100].
  int inner_columns = 9;
  int inner_rows = 6;
  /// Edge of one square (m), in (0, 1].
  double square_size = 0.025;

  bool IsValid(std::string* error) const;
};

/// What CalibrateCamera found.
struct CalibrationResult {
  /// Views that count as one: two views whose detected corners differ by
  /// less than this mean distance (pixels) show the board from the same
  /// pose, and a set of such views constrains nothing.
  static constexpr double kDuplicateViewPixels = 1.0;
  /// Distinct views (with the board found) a calibration needs.
  static constexpr int kMinDistinctViews = 5;

  CameraIntrinsics intrinsics;
  /// RMS reprojection error over all corners (pixels).
  double rms_reprojection_error = 0.0;
  /// Distinct views the calibration used.
  int images_used = 0;
  /// Images without a chessboard found, by file name.
  std::vector<std::string> rejected;
  /// Images left out as duplicates of an earlier view, as
  /// "<file> (as <earlier file>)".
  std::vector<std::string> duplicates;
  /// A few lines for a person, each ending in a newline: fx fy cx cy,
  /// distortion, RMS, images, the rejected and duplicate ones.
  std::string Report() const;
};

/// Calibrates intrinsics and distortion (k1 k2 p1 p2 k3) from every image
/// in `folder` (sorted by name) showing the chessboard. A view whose corners
/// lie within kDuplicateViewPixels (mean) of an earlier view's is left out
/// and listed in `duplicates`.
/// @throws InvalidArgument for invalid options; SensorConfigError when the
///         folder cannot be read, an image cannot be decoded (named), the
///         images differ in size, or fewer than 5 distinct views show the
///         board.
CalibrationResult CalibrateCamera(const std::string& folder, const ChessboardOptions& options);

}  // namespace boptgmm
