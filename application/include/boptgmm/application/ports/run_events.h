#pragma once
/// @file
/// The ports a long-running use-case talks to besides its task and store: a
/// clock, a stop request (Ctrl-C) and a sink for progress events.

#include <chrono>
#include <string>

namespace boptgmm {

/// Time as the use-cases need it. Not copyable or movable. Thread-safe.
class Clock {
 public:
  virtual ~Clock() = default;
  Clock(const Clock&) = delete;
  Clock& operator=(const Clock&) = delete;
  Clock(Clock&&) = delete;
  Clock& operator=(Clock&&) = delete;

  /// Monotonic time since an arbitrary origin, for durations.
  std::chrono::duration<double> Monotonic() const { return DoMonotonic(); }
  /// The current wall-clock time as ISO 8601 UTC, "2026-12-14T07:00:00Z".
  std::string UtcTimestamp() const { return DoUtcTimestamp(); }

 protected:
  Clock() = default;

 private:
  virtual std::chrono::duration<double> DoMonotonic() const = 0;
  virtual std::string DoUtcTimestamp() const = 0;
};

/// Tells a use-case that the user asked it to stop (Ctrl-C, SIGTERM). The
/// use-case finishes the episodes it is running (or halts them, on a task
/// with EnvironmentInfo::halt_on_stop), stores them and returns.
/// Thread-safe and async-signal-friendly in the implementations that matter.
class StopRequest {
 public:
  virtual ~StopRequest() = default;
  StopRequest(const StopRequest&) = delete;
  StopRequest& operator=(const StopRequest&) = delete;
  StopRequest(StopRequest&&) = delete;
  StopRequest& operator=(StopRequest&&) = delete;

  /// Whether a stop has been requested (stays true once it is).
  bool requested() const noexcept { return DoRequested(); }

 protected:
  StopRequest() = default;

 private:
  virtual bool DoRequested() const noexcept = 0;
};

/// A never-set stop request.
class NoStopRequest final : public StopRequest {
 public:
  NoStopRequest() = default;

 private:
  bool DoRequested() const noexcept override { return false; }
};

/// What an optimisation run is doing.
enum class RunPhase {
  /// Deep-evaluating the base policy.
  kBaseEvaluation,
  /// Running training episodes of a trial.
  kTraining,
  /// Deep-evaluating a new incumbent.
  kIncumbentEvaluation,
  /// Stopped (finished, interrupted or failed).
  kStopped,
};

/// "base evaluation", "training", "incumbent evaluation", "stopped".
const char* ToString(RunPhase phase);

/// Which event a RunProgress reports.
enum class RunEvent {
  /// The run started or resumed.
  kStarted,
  /// One episode (training or evaluation) was stored.
  kEpisode,
  /// One episode was aborted (the robot was lost, halted or faulted): its
  /// attempt was stored apart and it runs again; `message` says why.
  kEpisodeAborted,
  /// A trial was completed (or rejected as invalid).
  kTrial,
  /// A deep evaluation was completed.
  kEvaluation,
  /// The run stopped; `message` says why.
  kStopped,
};

/// A snapshot of a run's progress. Rates are in [0, 1]; a rate that is not
/// known yet is NaN.
struct RunProgress {
  RunEvent event = RunEvent::kStarted;
  RunPhase phase = RunPhase::kTraining;
  std::string run;
  /// Training episodes stored, and the run's budget of them.
  int training_episodes = 0;
  int training_budget = 0;
  /// Deep-evaluation episodes stored, and how many the current evaluation
  /// runs (0 outside an evaluation).
  int evaluation_episodes = 0;
  int evaluation_size = 0;
  /// Trials stored (pending included).
  int trials = 0;
  /// Success rate of the last completed trial.
  double trial_success = 0.0;
  /// Deep-evaluated success rate of the base policy and of the current
  /// incumbent.
  double base_success = 0.0;
  double incumbent_success = 0.0;
  /// Wall time this process has spent on the run so far, and the wall time
  /// of earlier processes (resumes) before it.
  std::chrono::duration<double> elapsed{0.0};
  std::chrono::duration<double> earlier{0.0};
  /// One human-readable line describing the event, e.g.
  /// "trial 12: 7/8 successes, cost 0.125".
  std::string message;
};

/// Receives progress events. Calls are serialised (never concurrent) but may
/// come from any of the use-case's worker threads. Must not throw (a display
/// problem must never stop a run on a robot).
class ProgressSink {
 public:
  virtual ~ProgressSink() = default;
  ProgressSink(const ProgressSink&) = delete;
  ProgressSink& operator=(const ProgressSink&) = delete;
  ProgressSink(ProgressSink&&) = delete;
  ProgressSink& operator=(ProgressSink&&) = delete;

  void Report(const RunProgress& progress) noexcept { DoReport(progress); }

 protected:
  ProgressSink() = default;

 private:
  virtual void DoReport(const RunProgress& progress) noexcept = 0;
};

/// Discards every event.
class NullProgressSink final : public ProgressSink {
 public:
  NullProgressSink() = default;

 private:
  void DoReport(const RunProgress&) noexcept override {}
};

}  // namespace boptgmm
