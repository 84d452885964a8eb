#pragma once
// A scripted SuccessSensor and its factory, for the episode-runner tests and
// as the reference implementation in the SuccessSensor contract suite
// (tests/contracts/success_sensor_contract.h): the progress is read from the
// observation's object_joint (plus an offset, so that the sensor can
// disagree with the environment), and a script says which measurements are
// invalid and when the camera is unavailable.

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "boptgmm/application/ports/success_sensor.h"

namespace boptgmm::testing {

/// What one FakeSuccessSensor does, episode after episode.
struct FakeSensorScript {
  /// progress = observation.object_joint + offset.
  double offset = 0.0;
  /// 1-based numbers of the Sample calls within an episode that are invalid
  /// (sorted or not); each with `problem`.
  std::vector<int> invalid_samples = {};
  /// Every Sample from this 1-based number on is invalid (0: none).
  int invalid_from_sample = 0;
  SensingProblem problem = SensingProblem::kMovingTagNotSeen;
  bool invalid_start = false;
  bool invalid_finish = false;
  /// Start / Finish throw SensorUnavailable.
  bool unavailable_at_start = false;
  bool unavailable_at_finish = false;
  /// Frames per measurement.
  int window = 3;
};

/// What every sensor of a factory did, summed (thread-safe).
struct FakeSensorLog {
  std::atomic<int> created{0};
  std::atomic<int> starts{0};
  std::atomic<int> samples{0};
  std::atomic<int> finishes{0};
};

class FakeSuccessSensor final : public SuccessSensor {
 public:
  FakeSuccessSensor(SuccessSensorInfo info, FakeSensorScript script, FakeSensorLog* log = nullptr)
      : info_(std::move(info)), script_(std::move(script)), log_(log) {}

  /// Sample calls in the current episode.
  int episode_samples() const { return samples_; }

 private:
  SuccessMeasurement Measure(const Observation& observation, bool valid) const {
    SuccessMeasurement m;
    m.valid = valid;
    m.problem = valid ? SensingProblem::kNone : script_.problem;
    m.progress = valid ? observation.object_joint + script_.offset : 0.0;
    m.frames = script_.window;
    m.time = observation.time.count();
    return m;
  }

  SuccessMeasurement DoStart(std::uint64_t /*episode_seed*/, const Observation& initial) override {
    if (log_ != nullptr) log_->starts.fetch_add(1);
    if (script_.unavailable_at_start) throw SensorUnavailable("fake camera: cannot open /dev/video9");
    started_ = true;
    samples_ = 0;
    return Measure(initial, !script_.invalid_start);
  }
  SuccessMeasurement DoSample(const Observation& observation) noexcept override {
    if (log_ != nullptr) log_->samples.fetch_add(1);
    if (!started_) {
      SuccessMeasurement none;
      none.problem = SensingProblem::kNoFrame;
      return none;
    }
    ++samples_;
    const bool listed = std::find(script_.invalid_samples.begin(), script_.invalid_samples.end(),
                                  samples_) != script_.invalid_samples.end();
    const bool late = script_.invalid_from_sample > 0 && samples_ >= script_.invalid_from_sample;
    return Measure(observation, !listed && !late);
  }
  SuccessMeasurement DoFinish(const Observation& final_observation) override {
    if (log_ != nullptr) log_->finishes.fetch_add(1);
    if (script_.unavailable_at_finish) throw SensorUnavailable("fake camera: stopped delivering frames");
    if (!started_) {
      SuccessMeasurement none;
      none.problem = SensingProblem::kNoFrame;
      return none;
    }
    started_ = false;
    return Measure(final_observation, !script_.invalid_finish);
  }
  std::string DoExplain(const SuccessMeasurement& m) const override {
    std::ostringstream out;
    if (m.valid) {
      out << "progress " << m.progress << " " << info_.progress_unit << " over " << m.frames
          << " frames";
    } else {
      out << ToString(m.problem) << " in " << m.frames << " of " << script_.window << " frames";
    }
    return out.str();
  }
  const SuccessSensorInfo& DoInfo() const override { return info_; }

  SuccessSensorInfo info_;
  FakeSensorScript script_;
  FakeSensorLog* log_;
  bool started_ = false;
  int samples_ = 0;
};

/// The info of the fake: threshold 1 m (the point mass's), grace 0.25 s,
/// every step sampled unless told otherwise.
inline SuccessSensorInfo FakeSensorInfo(double threshold = 1.0, double grace_seconds = 0.25,
                                        int sample_every_steps = 1) {
  SuccessSensorInfo info;
  info.name = "fake";
  info.progress_unit = "m";
  info.success_threshold = threshold;
  info.grace_period = std::chrono::duration<double>(grace_seconds);
  info.sample_every_steps = sample_every_steps;
  return info;
}

/// Sensor n (in creation order, throwing creations included) follows
/// scripts[min(n, size − 1)]; the creations listed in `unavailable` throw
/// SensorUnavailable instead.
class FakeSuccessSensorFactory final : public SuccessSensorFactory {
 public:
  FakeSuccessSensorFactory(SuccessSensorInfo info, std::vector<FakeSensorScript> scripts,
                           std::vector<int> unavailable = {})
      : info_(std::move(info)), scripts_(std::move(scripts)), unavailable_(std::move(unavailable)) {
    if (scripts_.empty()) scripts_.emplace_back();
  }

  mutable FakeSensorLog log;

 private:
  std::unique_ptr<SuccessSensor> DoCreate(int cell) const override {
    const int n = log.created.fetch_add(1);
    if (std::find(unavailable_.begin(), unavailable_.end(), n) != unavailable_.end()) {
      throw SensorUnavailable("fake camera of cell " + std::to_string(cell) + " cannot be opened");
    }
    const std::size_t i = std::min(static_cast<std::size_t>(n), scripts_.size() - 1);
    return std::make_unique<FakeSuccessSensor>(info_, scripts_[i], &log);
  }
  const SuccessSensorInfo& DoInfo() const override { return info_; }

  SuccessSensorInfo info_;
  std::vector<FakeSensorScript> scripts_;
  std::vector<int> unavailable_;
};

}  // namespace boptgmm::testing
