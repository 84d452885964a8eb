#pragma once
/// @file
/// Cameras as the success sensor sees them: grey images with their capture
/// time, the intrinsics that turn pixels into rays, a live or recorded
/// source of frames, and a camera that renders a simulated scene at a given
/// state (so that the same sensor can be rehearsed on simulated episodes).
/// Plain types only: no cv::Mat, no mjData.

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "boptgmm/application/ports/environment.h"
#include "boptgmm/domain/errors.h"

namespace boptgmm {

/// A camera or sensor device cannot be used now: it cannot be opened, it
/// stopped delivering frames, or it delivers frames of the wrong size. Like
/// EnvironmentUnavailable, a person can fix it.
class SensorUnavailable : public ExternalError {
 public:
  using ExternalError::ExternalError;
};

/// A pinhole camera with OpenCV's distortion model, in pixels: the numbers
/// OpenCV's calibration writes (camera_matrix, distortion_coefficients) and
/// a ROS camera_info holds (K, D).
struct CameraIntrinsics {
  /// Image size the calibration belongs to (pixels, > 0).
  int width = 0;
  int height = 0;
  /// Focal lengths and principal point (pixels).
  double fx = 0.0;
  double fy = 0.0;
  double cx = 0.0;
  double cy = 0.0;
  /// k1 k2 p1 p2 [k3 [k4 k5 k6]] in OpenCV's order: 0, 4, 5 or 8 values;
  /// empty = no distortion.
  std::vector<double> distortion;

  /// True when the size is positive, fx, fy > 0, the principal point inside
  /// the image, and every number finite with an allowed count; otherwise
  /// writes which field is wrong, with its value, into *error.
  bool IsValid(std::string* error) const;
};

/// One 8-bit grey image, row-major, stride = width.
struct CameraFrame {
  int width = 0;
  int height = 0;
  /// width × height bytes.
  std::vector<std::uint8_t> gray;
  /// Capture time on the source's clock: a live camera's steady clock, a
  /// video file's presentation time, a folder's frame index / nominal rate,
  /// a rendered scene's simulation time.
  std::chrono::duration<double> time{0.0};
  /// 0, 1, 2, … in capture order; a gap means frames were dropped.
  std::int64_t sequence = 0;
};

/// A source of frames: a V4L2 device, a video file, a folder of images.
/// One reader; not copyable or movable.
class CameraSource {
 public:
  virtual ~CameraSource() = default;
  CameraSource(const CameraSource&) = delete;
  CameraSource& operator=(const CameraSource&) = delete;
  CameraSource(CameraSource&&) = delete;
  CameraSource& operator=(CameraSource&&) = delete;

  /// Blocks for the next frame and writes it into *frame (reusing its
  /// buffer). Returns false at the end of a recording.
  /// @throws SensorUnavailable when the device fails or a frame cannot be
  ///         decoded (the message names the source and the frame).
  bool Read(CameraFrame* frame) { return DoRead(frame); }

  /// "v4l2 /dev/video0 640×480 MJPG 30 fps", "video run.mp4", "images frames/".
  std::string Describe() const { return DoDescribe(); }

 protected:
  CameraSource() = default;

 private:
  virtual bool DoRead(CameraFrame* frame) = 0;
  virtual std::string DoDescribe() const = 0;
};

/// A camera that renders a simulated scene: the frame a fixed camera would
/// see when the task of `episode_seed` stands as `observation` says (object
/// pose from the seed, object joints and end effector from the
/// observation). One per thread; not copyable or movable.
class SceneCamera {
 public:
  virtual ~SceneCamera() = default;
  SceneCamera(const SceneCamera&) = delete;
  SceneCamera& operator=(const SceneCamera&) = delete;
  SceneCamera(SceneCamera&&) = delete;
  SceneCamera& operator=(SceneCamera&&) = delete;

  /// Renders into *frame (reusing its buffer); `frame_index` counts the
  /// frames of the episode and seeds the image noise, so the same arguments
  /// give the same pixels. frame->time = observation.time.
  /// @throws ExternalError when rendering fails.
  void Render(std::uint64_t episode_seed, const Observation& observation, int frame_index,
              CameraFrame* frame) {
    DoRender(episode_seed, observation, frame_index, frame);
  }

  /// The camera's exact intrinsics (no distortion).
  const CameraIntrinsics& intrinsics() const { return DoIntrinsics(); }

 protected:
  SceneCamera() = default;

 private:
  virtual void DoRender(std::uint64_t episode_seed, const Observation& observation,
                        int frame_index, CameraFrame* frame) = 0;
  virtual const CameraIntrinsics& DoIntrinsics() const = 0;
};

}  // namespace boptgmm
