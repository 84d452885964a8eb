#pragma once
/// @file
/// The port that measures a task's progress from outside the robot, as a
/// real cell must (nobody reads a drawer's joint): the paper's markers, the
/// displacement or rotation of a tag on the moving part in the frame of a
/// static tag. Separate from the environment: the episode runner starts it
/// at each reset, samples it while the episode runs and asks it at the end,
/// and decides success from it when one is configured.
///
/// Adapters: AprilTag on a live camera, a video file or a folder of images,
/// and AprilTag on frames rendered from the simulated scenes (adapters/vision
/// with a SceneCamera from adapters/mujoco); fakes in the tests.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "boptgmm/application/ports/camera.h"
#include "boptgmm/application/ports/environment.h"

namespace boptgmm {

/// Why a measurement is not valid.
enum class SensingProblem {
  kNone,
  /// Start has not been called, or no frame has arrived since.
  kNoFrame,
  /// The newest frame is older than the sensor allows (a stalled camera).
  kStaleFrame,
  /// The static tag (the reference) is not in the frame.
  kStaticTagNotSeen,
  /// The moving tag is not in the frame.
  kMovingTagNotSeen,
  /// A tag id appears more than once: which one is meant cannot be told.
  kDuplicateTag,
  /// The tags' relative pose is not plausible (the tags too far apart, a
  /// reprojection error above the limit, a non-finite pose).
  kImplausiblePose,
  /// A frame does not have the calibrated size.
  kWrongFrameSize,
};

/// "none", "no_frame", "stale_frame", "static_tag_not_seen",
/// "moving_tag_not_seen", "duplicate_tag", "implausible_pose",
/// "wrong_frame_size".
std::string_view ToString(SensingProblem problem);

/// One measurement: a median over the sensor's window of frames.
struct SuccessMeasurement {
  /// True when every frame of the window gave a plausible relative pose.
  bool valid = false;
  /// Progress since Start (m along the axis, or rad about the hinge), in
  /// the sensor's unit; meaningful only when valid.
  double progress = 0.0;
  /// Why not valid (kNone when valid): the problem of the newest bad frame.
  SensingProblem problem = SensingProblem::kNoFrame;
  /// Frames the value is the median of.
  int frames = 0;
  /// Capture time of the newest frame used, on the episode's clock (s since
  /// Start's observation for a rendered camera; since Start for a live one).
  double time = 0.0;
};

/// Static facts about a sensor.
struct SuccessSensorInfo {
  /// "apriltag", "apriltag-sim", "fake".
  std::string name;
  /// "m" or "rad".
  std::string progress_unit;
  /// Success when the progress at the end reaches this (in progress_unit).
  double success_threshold = 0.0;
  /// While an episode runs, the runner stops it (halting the robot) once a
  /// sample reaches success_threshold + stop_margin (≥ 0, progress_unit):
  /// the scene then stands clearly past the threshold, so the verdict at
  /// the end does not hang on the sensor's last millimetre.
  double stop_margin = 0.0;
  /// A sensor that cannot measure for longer than this while an episode
  /// runs ends the episode as aborted (seconds of observation time).
  std::chrono::duration<double> grace_period{2.0};
  /// Control steps between samples while an episode runs (≥ 1): a live
  /// camera is cheap to sample every step, a rendered one is not.
  int sample_every_steps = 1;

  /// True when the name and unit are set, the threshold finite, the stop
  /// margin finite and ≥ 0, the grace period finite and ≥ 0 and
  /// sample_every_steps ≥ 1; otherwise writes
  /// which field is wrong, with its value, into *error.
  bool IsValid(std::string* error) const;
};

/// Measures one cell's episodes, one at a time. Not copyable or movable;
/// one per worker thread.
class SuccessSensor {
 public:
  virtual ~SuccessSensor() = default;
  SuccessSensor(const SuccessSensor&) = delete;
  SuccessSensor& operator=(const SuccessSensor&) = delete;
  SuccessSensor(SuccessSensor&&) = delete;
  SuccessSensor& operator=(SuccessSensor&&) = delete;

  /// Starts an episode right after the environment's Reset: takes the
  /// reference (the closed scene) over the window, so that progress is 0
  /// there. Returns the reference measurement; when it is not valid the
  /// episode cannot be judged and the runner aborts it. Not real-time (a
  /// live camera waits up to the grace period for frames).
  /// @throws SensorUnavailable when the camera fails.
  SuccessMeasurement Start(std::uint64_t episode_seed, const Observation& initial) {
    return DoStart(episode_seed, initial);
  }

  /// The progress now, while the episode runs. Never throws, and on a live
  /// camera returns at once without allocating (it reads what the capture
  /// threads measured last); a rendered camera renders here.
  SuccessMeasurement Sample(const Observation& observation) noexcept {
    return DoSample(observation);
  }

  /// The progress at the end of the episode, over a window of frames taken
  /// after it ended (`final_observation` is the scene's last state). Not
  /// real-time. @throws SensorUnavailable when the camera fails.
  SuccessMeasurement Finish(const Observation& final_observation) {
    return DoFinish(final_observation);
  }

  /// A sentence for a person about `measurement` ("moving tag 1 not seen in
  /// 5 of 5 frames"); for a valid one, its value and frame count.
  std::string Explain(const SuccessMeasurement& measurement) const {
    return DoExplain(measurement);
  }

  const SuccessSensorInfo& info() const { return DoInfo(); }

 protected:
  SuccessSensor() = default;

 private:
  virtual SuccessMeasurement DoStart(std::uint64_t episode_seed, const Observation& initial) = 0;
  virtual SuccessMeasurement DoSample(const Observation& observation) noexcept = 0;
  virtual SuccessMeasurement DoFinish(const Observation& final_observation) = 0;
  virtual std::string DoExplain(const SuccessMeasurement& measurement) const = 0;
  virtual const SuccessSensorInfo& DoInfo() const = 0;
};

/// Makes one sensor per worker (cell). Thread-safe.
class SuccessSensorFactory {
 public:
  virtual ~SuccessSensorFactory() = default;
  SuccessSensorFactory(const SuccessSensorFactory&) = delete;
  SuccessSensorFactory& operator=(const SuccessSensorFactory&) = delete;
  SuccessSensorFactory(SuccessSensorFactory&&) = delete;
  SuccessSensorFactory& operator=(SuccessSensorFactory&&) = delete;

  /// The sensor watching `cell` (the same cell numbers as the
  /// EnvironmentFactory's). @throws SensorUnavailable when its camera
  /// cannot be opened; InvalidArgument for cell < 0.
  std::unique_ptr<SuccessSensor> Create(int cell) const;

  const SuccessSensorInfo& info() const { return DoInfo(); }

 protected:
  SuccessSensorFactory() = default;

 private:
  virtual std::unique_ptr<SuccessSensor> DoCreate(int cell) const = 0;
  virtual const SuccessSensorInfo& DoInfo() const = 0;
};

}  // namespace boptgmm
