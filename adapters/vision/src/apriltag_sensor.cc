// The AprilTag success sensors: on a live camera or a recording (a capture
// thread, a pool of detection threads, a ring of measured frames that Sample
// reads without allocating), and on frames a SceneCamera renders (fully
// deterministic: every frame is a function of the episode).

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "apriltag_sensor_internal.h"
#include "boptgmm/adapters/vision/apriltag_sensor.h"
#include "boptgmm/adapters/vision/sensor_tools.h"
#include "boptgmm/application/ports/camera.h"
#include "boptgmm/application/ports/success_sensor.h"
#include "boptgmm/domain/errors.h"
#include "tag_measurer.h"
#include "vision_io.h"

namespace boptgmm {
namespace {

using SteadyClock = std::chrono::steady_clock;

// What the sensor keeps of one measured frame.
struct MeasuredFrame {
  std::int64_t sequence = 0;
  // The source's time of the frame (s).
  double time = 0.0;
  // When the capture thread read it (live sensor only).
  SteadyClock::time_point captured{};
  SensingProblem problem = SensingProblem::kNoFrame;
  double coordinate = 0.0;
  Eigen::Matrix3d R_static_moving = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_static_moving = Eigen::Vector3d::Zero();
};

MeasuredFrame Keep(const FrameReport& report, SteadyClock::time_point captured) {
  MeasuredFrame kept;
  kept.sequence = report.sequence;
  kept.time = report.time;
  kept.captured = captured;
  kept.problem = report.problem;
  kept.coordinate = report.coordinate;
  kept.R_static_moving = report.R_static_moving;
  kept.p_static_moving = report.p_static_moving;
  return kept;
}

// The reference pose an episode's progress is measured from.
struct Reference {
  bool set = false;
  Eigen::Matrix3d R_static_moving = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_static_moving = Eigen::Vector3d::Zero();
};

// Median of values[0, n) (n ≥ 1); reorders them. Allocates nothing.
double Median(double* values, int n) {
  std::nth_element(values, values + n / 2, values + n);
  const double upper = values[n / 2];
  if (n % 2 == 1) return upper;
  return 0.5 * (*std::max_element(values, values + n / 2) + upper);
}

// The reference of a window of valid frames: the pose of the frame whose
// progress from the first frame is the median (a real pose, unlike a
// per-component median; measured from a frame, not by the raw coordinate,
// so rotations that straddle ±π order correctly).
Reference ChooseReference(const AprilTagSensorConfig& config, const MeasuredFrame* frames, int n) {
  std::vector<double> offset(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    offset[static_cast<std::size_t>(i)] = vision::ProgressBetween(
        config, frames[0].R_static_moving, frames[0].p_static_moving, frames[i].R_static_moving,
        frames[i].p_static_moving);
  }
  std::vector<int> order(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) order[static_cast<std::size_t>(i)] = i;
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    const double oa = offset[static_cast<std::size_t>(a)], ob = offset[static_cast<std::size_t>(b)];
    return oa < ob || (oa == ob && frames[a].sequence < frames[b].sequence);
  });
  const MeasuredFrame& median = frames[order[static_cast<std::size_t>((n - 1) / 2)]];
  return Reference{true, median.R_static_moving, median.p_static_moving};
}

// One measurement from `n` frames in capture order (oldest first): valid
// only when there are `window` of them, all valid, and a reference is set;
// `progress` is scratch for n values. Allocates nothing.
SuccessMeasurement Summarise(const AprilTagSensorConfig& config, const Reference& reference,
                             SensingProblem no_reference_problem, const MeasuredFrame* frames, int n,
                             double* progress, double time_origin) {
  SuccessMeasurement measurement;
  measurement.frames = n;
  if (n == 0) {
    measurement.problem = SensingProblem::kNoFrame;
    return measurement;
  }
  measurement.time = frames[n - 1].time - time_origin;
  for (int i = n - 1; i >= 0; --i) {
    if (frames[i].problem != SensingProblem::kNone) {
      measurement.problem = frames[i].problem;
      return measurement;
    }
  }
  if (n < config.window) {
    measurement.problem = SensingProblem::kNoFrame;
    return measurement;
  }
  if (!reference.set) {
    measurement.problem = no_reference_problem;
    return measurement;
  }
  for (int i = 0; i < n; ++i) {
    progress[i] = vision::ProgressBetween(config, reference.R_static_moving, reference.p_static_moving,
                                          frames[i].R_static_moving, frames[i].p_static_moving);
  }
  measurement.valid = true;
  measurement.problem = SensingProblem::kNone;
  measurement.progress = Median(progress, n);
  return measurement;
}

std::string Fixed(double value, int digits) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", digits, value);
  return text;
}

std::string ExplainMeasurement(const AprilTagSensorConfig& config, const SuccessMeasurement& m) {
  const std::string frames = " (" + std::to_string(m.frames) + (m.frames == 1 ? " frame" : " frames") + ")";
  if (m.valid) {
    if (config.measure == ProgressMeasure::kRotation) {
      return "progress " + Fixed(m.progress, 4) + " rad (" + Fixed(m.progress * 180.0 / M_PI, 2) + " deg)" + frames;
    }
    return "progress " + Fixed(m.progress, 4) + " m" + frames;
  }
  const std::string static_tag = "static tag " + std::to_string(config.static_tag.id);
  const std::string moving_tag = "moving tag " + std::to_string(config.moving_tag.id);
  switch (m.problem) {
    case SensingProblem::kNone: return "no valid measurement" + frames;
    case SensingProblem::kNoFrame:
      return "fewer than " + std::to_string(config.window) + " frames measured" + frames;
    case SensingProblem::kStaleFrame:
      return "the newest frame is older than " + Fixed(config.max_frame_age_seconds, 3) + " s (camera stalled?)";
    case SensingProblem::kStaticTagNotSeen: return static_tag + " not seen in the newest bad frame" + frames;
    case SensingProblem::kMovingTagNotSeen: return moving_tag + " not seen in the newest bad frame" + frames;
    case SensingProblem::kDuplicateTag:
      return "tag " + std::to_string(config.static_tag.id) + " or " + std::to_string(config.moving_tag.id) +
             " seen more than once in a frame" + frames;
    case SensingProblem::kImplausiblePose:
      return "implausible relative pose of " + moving_tag + " to " + static_tag + " (more than " +
             Fixed(config.max_tag_distance, 3) + " m apart or reprojection error above " +
             Fixed(config.max_reprojection_error, 2) + " px)" + frames;
    case SensingProblem::kWrongFrameSize:
      return "a frame is not " + std::to_string(config.intrinsics.width) + "x" +
             std::to_string(config.intrinsics.height) + ", the calibrated size" + frames;
  }
  return std::string(ToString(m.problem)) + frames;
}

SuccessSensorInfo MakeInfo(const AprilTagSensorConfig& config, const std::string& name) {
  SuccessSensorInfo info;
  info.name = name;
  info.progress_unit = config.progress_unit();
  info.success_threshold = config.success_threshold;
  info.stop_margin = config.stop_margin;
  info.grace_period = std::chrono::duration<double>(config.grace_seconds);
  info.sample_every_steps = config.sample_every_steps;
  return info;
}

// ---------------------------------------------------------------- live --

// A live camera or a recording. The capture thread reads frames into a
// one-frame mailbox (a live camera overwrites an unprocessed frame and
// counts a drop; a recording waits unless paced); detection threads take
// frames from it, measure them and put the results into a ring.
class LiveTagSensor final : public SuccessSensor {
 public:
  LiveTagSensor(const AprilTagSensorConfig& config, const SuccessSensorInfo& info,
                std::unique_ptr<CameraSource> source, bool live_device)
      : config_(config),
        info_(info),
        source_(std::move(source)),
        description_(source_->Describe()),
        live_(live_device || config.camera.paced),
        capturing_(live_device),
        ring_(static_cast<std::size_t>(std::max(64, 4 * config.window))),
        scratch_(ring_.size()),
        progress_(ring_.size()) {
    for (int i = 0; i < config_.detection_threads; ++i) workers_.push_back(std::make_unique<Worker>(config_));
    capture_thread_ = std::thread([this] { CaptureLoop(); });
    for (auto& worker : workers_) worker->thread = std::thread([this, w = worker.get()] { DetectLoop(w); });
  }

  ~LiveTagSensor() override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stopping_ = true;
    }
    changed_.notify_all();
    capture_thread_.join();
    for (auto& worker : workers_) worker->thread.join();
  }

  vision::LiveSensorCounts Counts() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return vision::LiveSensorCounts{captured_, measured_, dropped_, ended_};
  }

 private:
  struct Worker {
    explicit Worker(const AprilTagSensorConfig& config) : measurer(config) {}
    vision::TagMeasurer measurer;
    CameraFrame frame;
    FrameReport report;
    std::thread thread;
  };

  void CaptureLoop() {
    CameraFrame frame;
    try {
      {
        std::unique_lock<std::mutex> lock(mutex_);
        changed_.wait(lock, [this] { return capturing_ || stopping_; });
        if (stopping_) return;
      }
      SteadyClock::time_point first_wall{};
      double first_time = 0.0;
      bool first = true;
      while (true) {
        if (!source_->Read(&frame)) {
          std::lock_guard<std::mutex> lock(mutex_);
          ended_ = true;
          break;
        }
        std::unique_lock<std::mutex> lock(mutex_);
        if (config_.camera.paced && !first) {
          // Deliver the recording at its own frame times.
          const auto due = first_wall + std::chrono::duration_cast<SteadyClock::duration>(
                                            std::chrono::duration<double>(frame.time.count() - first_time));
          changed_.wait_until(lock, due, [this] { return stopping_; });
        }
        if (first) {
          first_wall = SteadyClock::now();
          first_time = frame.time.count();
          first = false;
        }
        if (!live_) changed_.wait(lock, [this] { return !mailbox_full_ || stopping_; });
        if (stopping_) return;
        if (mailbox_full_) ++dropped_;
        std::swap(mailbox_, frame);
        mailbox_captured_ = SteadyClock::now();
        mailbox_full_ = true;
        ++captured_;
        lock.unlock();
        changed_.notify_all();
      }
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(mutex_);
      failed_ = true;
      failure_ = description_ + ": " + e.what();
    }
    changed_.notify_all();
  }

  void DetectLoop(Worker* worker) {
    while (true) {
      SteadyClock::time_point captured;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        changed_.wait(lock, [this] { return mailbox_full_ || stopping_; });
        if (stopping_) return;
        std::swap(worker->frame, mailbox_);
        captured = mailbox_captured_;
        mailbox_full_ = false;
      }
      changed_.notify_all();
      worker->measurer.Measure(worker->frame, &worker->report);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        ring_[ring_next_] = Keep(worker->report, captured);
        ring_next_ = (ring_next_ + 1) % ring_.size();
        ring_count_ = std::min(ring_count_ + 1, ring_.size());
        ++measured_;
      }
      changed_.notify_all();
    }
  }

  // Copies the ring's frames captured at or after `since` into scratch_,
  // oldest first; returns how many. Under mutex_.
  int CollectSince(SteadyClock::time_point since) {
    int n = 0;
    for (std::size_t i = 0; i < ring_count_; ++i) {
      const MeasuredFrame& frame = ring_[(ring_next_ + ring_.size() - ring_count_ + i) % ring_.size()];
      if (frame.captured >= since) scratch_[static_cast<std::size_t>(n++)] = frame;
    }
    std::sort(scratch_.begin(), scratch_.begin() + n,
              [](const MeasuredFrame& a, const MeasuredFrame& b) { return a.sequence < b.sequence; });
    return n;
  }

  // Waits up to the grace period for `window` frames captured after now and
  // leaves them in scratch_, oldest first; returns how many. A recording
  // that has ended shows its last frames: then they are used.
  // @throws SensorUnavailable when the camera failed.
  int WaitForWindow(SteadyClock::time_point* since) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (failed_) throw SensorUnavailable(failure_);
    *since = SteadyClock::now();
    if (!capturing_) {
      capturing_ = true;
      changed_.notify_all();
    }
    const auto deadline = *since + std::chrono::duration_cast<SteadyClock::duration>(
                                       std::chrono::duration<double>(config_.grace_seconds));
    int n = 0;
    const auto ready = [&] {
      n = CollectSince(*since);
      return n >= config_.window || failed_ || (ended_ && measured_ + dropped_ == captured_);
    };
    changed_.wait_until(lock, deadline, ready);
    if (failed_) throw SensorUnavailable(failure_);
    // The first `window` frames after the call.
    n = CollectSince(*since);
    if (n >= config_.window || !ended_) return std::min(n, config_.window);
    // The recording's last frames.
    n = CollectSince(SteadyClock::time_point{});
    const int use = std::min(n, config_.window);
    std::move(scratch_.begin() + (n - use), scratch_.begin() + n, scratch_.begin());
    return use;
  }

  SuccessMeasurement DoStart(std::uint64_t /*episode_seed*/, const Observation& /*initial*/) override {
    SteadyClock::time_point since;
    const int n = WaitForWindow(&since);
    reference_ = Reference{};
    start_wall_ = since;
    started_ = true;
    bool all_valid = n == config_.window;
    for (int i = 0; i < n; ++i) all_valid = all_valid && scratch_[static_cast<std::size_t>(i)].problem == SensingProblem::kNone;
    if (all_valid) reference_ = ChooseReference(config_, scratch_.data(), n);
    return Measure(n);
  }

  SuccessMeasurement DoSample(const Observation& /*observation*/) noexcept override {
    if (!started_) return SuccessMeasurement{};
    int n = 0;
    bool stale = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      // The newest `window` measured frames.
      n = static_cast<int>(std::min<std::size_t>(ring_count_, static_cast<std::size_t>(config_.window)));
      for (std::size_t i = 0; i < ring_count_; ++i) {
        scratch_[i] = ring_[(ring_next_ + ring_.size() - ring_count_ + i) % ring_.size()];
      }
      std::partial_sort(scratch_.begin(), scratch_.begin() + n, scratch_.begin() + static_cast<long>(ring_count_),
                        [](const MeasuredFrame& a, const MeasuredFrame& b) { return a.sequence > b.sequence; });
      std::reverse(scratch_.begin(), scratch_.begin() + n);
      // A failed camera delivers no more frames: its samples are stale at
      // once. An ended recording is judged by its frames, not by the wall
      // clock.
      stale = failed_;
      if (n > 0 && !ended_ && !failed_) {
        const double age = std::chrono::duration<double>(SteadyClock::now() - scratch_[static_cast<std::size_t>(n - 1)].captured).count();
        stale = age > config_.max_frame_age_seconds;
      }
    }
    SuccessMeasurement measurement = Measure(n);
    if (stale) {
      measurement.valid = false;
      measurement.problem = SensingProblem::kStaleFrame;
    }
    return measurement;
  }

  SuccessMeasurement DoFinish(const Observation& /*final_observation*/) override {
    SteadyClock::time_point since;
    const int n = WaitForWindow(&since);
    return Measure(n);
  }

  // The measurement of scratch_[0, n); time on the clock started by Start.
  SuccessMeasurement Measure(int n) {
    SuccessMeasurement measurement = Summarise(config_, reference_, SensingProblem::kNoFrame, scratch_.data(), n,
                                               progress_.data(), 0.0);
    if (n > 0) {
      measurement.time =
          std::chrono::duration<double>(scratch_[static_cast<std::size_t>(n - 1)].captured - start_wall_).count();
    }
    return measurement;
  }

  std::string DoExplain(const SuccessMeasurement& measurement) const override {
    std::string text = ExplainMeasurement(config_, measurement);
    std::lock_guard<std::mutex> lock(mutex_);
    if (!measurement.valid && failed_) text += "; the camera failed: " + failure_;
    return text;
  }
  const SuccessSensorInfo& DoInfo() const override { return info_; }

  const AprilTagSensorConfig config_;
  const SuccessSensorInfo info_;
  const std::unique_ptr<CameraSource> source_;
  const std::string description_;
  // Drop unprocessed frames (a live camera, a paced recording) rather than
  // hold the source back.
  const bool live_;

  mutable std::mutex mutex_;
  std::condition_variable changed_;
  // Guarded by mutex_:
  bool capturing_;
  bool stopping_ = false;
  bool ended_ = false;
  bool failed_ = false;
  std::string failure_;
  CameraFrame mailbox_;
  bool mailbox_full_ = false;
  SteadyClock::time_point mailbox_captured_{};
  std::vector<MeasuredFrame> ring_;
  std::size_t ring_next_ = 0;
  std::size_t ring_count_ = 0;
  std::int64_t captured_ = 0;
  std::int64_t measured_ = 0;
  std::int64_t dropped_ = 0;

  // The episode thread's own (Start, Sample, Finish):
  std::vector<MeasuredFrame> scratch_;
  std::vector<double> progress_;
  Reference reference_;
  bool started_ = false;
  SteadyClock::time_point start_wall_{};

  std::vector<std::unique_ptr<Worker>> workers_;
  std::thread capture_thread_;
};

class LiveTagSensorFactory final : public SuccessSensorFactory {
 public:
  explicit LiveTagSensorFactory(const AprilTagSensorConfig& config)
      : config_(config), info_(MakeInfo(config, "apriltag")) {}

 private:
  std::unique_ptr<SuccessSensor> DoCreate(int cell) const override {
    if (cell != 0) {
      throw InvalidArgument("the apriltag sensor has one camera, which serves cell 0 only; asked for cell " +
                            std::to_string(cell));
    }
    std::unique_ptr<CameraSource> source =
        OpenCameraSource(vision::CameraAtCalibratedSize(config_.camera, config_.intrinsics));
    const bool device = config_.camera.uri.rfind("v4l2:", 0) == 0;
    return std::make_unique<LiveTagSensor>(config_, info_, std::move(source), device);
  }
  const SuccessSensorInfo& DoInfo() const override { return info_; }

  const AprilTagSensorConfig config_;
  const SuccessSensorInfo info_;
};

// --------------------------------------------------------------- scene --

class SceneTagSensor final : public SuccessSensor {
 public:
  SceneTagSensor(AprilTagSensorConfig config, const SuccessSensorInfo& info, std::unique_ptr<SceneCamera> camera)
      : config_(std::move(config)),
        info_(info),
        camera_(std::move(camera)),
        measurer_(config_),
        window_(static_cast<std::size_t>(config_.window)),
        ordered_(window_.size()),
        progress_(window_.size()) {}

 private:
  // Renders and measures frame `frame_index_` of the scene at `observation`
  // into the window. @throws ExternalError when rendering fails.
  void RenderNext(const Observation& observation) {
    camera_->Render(seed_, observation, frame_index_, &frame_);
    frame_.sequence = frame_index_;
    ++frame_index_;
    measurer_.Measure(frame_, &report_);
    window_[next_] = Keep(report_, SteadyClock::time_point{});
    next_ = (next_ + 1) % window_.size();
    count_ = std::min(count_ + 1, window_.size());
  }

  // Renders a whole window at `observation`.
  void RenderWindow(const Observation& observation) {
    try {
      for (int i = 0; i < config_.window; ++i) RenderNext(observation);
    } catch (const SensorUnavailable&) {
      throw;
    } catch (const ExternalError& e) {
      throw SensorUnavailable(std::string("scene camera: ") + e.what());
    }
  }

  // Copies the window into ordered_, oldest first.
  void Order() {
    for (std::size_t i = 0; i < count_; ++i) ordered_[i] = window_[(next_ + window_.size() - count_ + i) % window_.size()];
  }

  SuccessMeasurement Measure() {
    Order();
    return Summarise(config_, reference_, start_problem_, ordered_.data(), static_cast<int>(count_),
                     progress_.data(), 0.0);
  }

  SuccessMeasurement DoStart(std::uint64_t episode_seed, const Observation& initial) override {
    seed_ = episode_seed;
    frame_index_ = 0;
    count_ = 0;
    next_ = 0;
    reference_ = Reference{};
    start_problem_ = SensingProblem::kNoFrame;
    started_ = false;
    RenderWindow(initial);
    started_ = true;
    Order();
    bool all_valid = true;
    for (std::size_t i = 0; i < count_; ++i) all_valid = all_valid && ordered_[i].problem == SensingProblem::kNone;
    if (all_valid) reference_ = ChooseReference(config_, ordered_.data(), static_cast<int>(count_));
    const SuccessMeasurement measurement = Measure();
    if (!measurement.valid) start_problem_ = measurement.problem;
    return measurement;
  }

  SuccessMeasurement DoSample(const Observation& observation) noexcept override {
    if (!started_) return SuccessMeasurement{};
    try {
      RenderNext(observation);
    } catch (...) {
      // A camera that cannot render gives no frame; Finish reports why.
      SuccessMeasurement none;
      none.problem = SensingProblem::kNoFrame;
      return none;
    }
    return Measure();
  }

  SuccessMeasurement DoFinish(const Observation& final_observation) override {
    if (!started_) return SuccessMeasurement{};
    count_ = 0;
    next_ = 0;
    RenderWindow(final_observation);
    return Measure();
  }

  std::string DoExplain(const SuccessMeasurement& measurement) const override {
    return ExplainMeasurement(config_, measurement);
  }
  const SuccessSensorInfo& DoInfo() const override { return info_; }

  const AprilTagSensorConfig config_;
  const SuccessSensorInfo info_;
  const std::unique_ptr<SceneCamera> camera_;
  vision::TagMeasurer measurer_;
  CameraFrame frame_;
  FrameReport report_;
  // The last `window` measured frames, a ring.
  std::vector<MeasuredFrame> window_;
  std::size_t next_ = 0;
  std::size_t count_ = 0;
  std::vector<MeasuredFrame> ordered_;
  std::vector<double> progress_;
  std::uint64_t seed_ = 0;
  int frame_index_ = 0;
  bool started_ = false;
  Reference reference_;
  // What Sample reports when Start found no reference.
  SensingProblem start_problem_ = SensingProblem::kNoFrame;
};

class SceneTagSensorFactory final : public SuccessSensorFactory {
 public:
  SceneTagSensorFactory(const AprilTagSensorConfig& config, SceneCameraFactory cameras)
      : config_(config), info_(MakeInfo(config, "apriltag-sim")), cameras_(std::move(cameras)) {}

 private:
  std::unique_ptr<SuccessSensor> DoCreate(int /*cell*/) const override {
    std::unique_ptr<SceneCamera> camera = cameras_();
    if (!camera) throw InvalidArgument("apriltag-sim: the scene camera factory made no camera");
    AprilTagSensorConfig config = config_;
    config.intrinsics = camera->intrinsics();
    std::string why;
    if (!config.IsValid(&why)) throw InvalidArgument("apriltag-sim: invalid sensor config with the scene camera: " + why);
    return std::make_unique<SceneTagSensor>(std::move(config), info_, std::move(camera));
  }
  const SuccessSensorInfo& DoInfo() const override { return info_; }

  const AprilTagSensorConfig config_;
  const SuccessSensorInfo info_;
  const SceneCameraFactory cameras_;
};

}  // namespace

namespace vision {

LiveSensorCounts CountsOf(const SuccessSensor& sensor) {
  const auto* live = dynamic_cast<const LiveTagSensor*>(&sensor);
  if (live == nullptr) throw InvalidArgument("CountsOf: not a sensor made by MakeAprilTagSensorFactory");
  return live->Counts();
}

}  // namespace vision

std::unique_ptr<SuccessSensorFactory> MakeAprilTagSensorFactory(const AprilTagSensorConfig& config) {
  std::string why;
  if (!config.IsValid(&why)) throw InvalidArgument("apriltag sensor: invalid config: " + why);
  if (config.camera.uri.empty()) throw InvalidArgument("apriltag sensor: camera.uri is empty (no camera to read)");
  return std::make_unique<LiveTagSensorFactory>(config);
}

std::unique_ptr<SuccessSensorFactory> MakeAprilTagSceneSensorFactory(const AprilTagSensorConfig& config,
                                                                     SceneCameraFactory cameras) {
  std::string why;
  if (!vision::IsValidApartFromIntrinsics(config, &why)) {
    throw InvalidArgument("apriltag-sim sensor: invalid config: " + why);
  }
  if (!cameras) throw InvalidArgument("apriltag-sim sensor: no scene camera factory");
  return std::make_unique<SceneTagSensorFactory>(config, std::move(cameras));
}

}  // namespace boptgmm
