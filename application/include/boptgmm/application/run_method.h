#pragma once
/// @file
/// The method seam of an optimisation run: what improves the policy between
/// trials (Bayesian optimisation, the online-GMM baseline, later SAC-GMM or
/// behaviour cloning) is a RunMethod; everything every method shares —
/// storing and replaying the history, running episode batches in parallel,
/// deep evaluations, the budget, the target, stop requests and progress — is
/// the run's RunSteps, which the method drives.
///
/// A method is a deterministic function of the settings, the base policy
/// (and demonstrations) and the outcomes of earlier episodes. It never talks
/// to the store: it asks RunSteps for each step, and RunSteps either performs
/// the step and stores it or, on resume, checks the step against the stored
/// one bit for bit and returns the stored outcome. So a method written once
/// resumes exactly, without code of its own for it.

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "boptgmm/application/episodes.h"
#include "boptgmm/application/optimize_settings.h"
#include "boptgmm/application/ports/environment.h"
#include "boptgmm/application/ports/trial_store.h"
#include "boptgmm/domain/demonstration.h"
#include "boptgmm/domain/gmm.h"

namespace boptgmm {

/// How a trial ended, as the optimiser is told and the store records it.
enum class TrialFate {
  /// At least one episode counted: the cost is 1 − successes / counted.
  kScored,
  /// Every episode ended by a simulation (or device) error, which is not the
  /// policy's doing: there is no cost; the optimiser is told the trial
  /// failed.
  kUnscored,
  /// The update was rejected before any episode ran; told as failed.
  kInvalid,
};

/// The one place a trial's cost and fate are decided.
struct TrialVerdict {
  TrialFate fate = TrialFate::kScored;
  /// Successful episodes, and the episodes that count toward the cost (those
  /// that did not end in kSimulationError).
  int successes = 0;
  int counted = 0;
  /// 1 − successes / counted for kScored; NaN otherwise (nothing was
  /// measured, and the optimiser was told TellFailed).
  double cost = 0.0;

  /// successes / counted, NaN when nothing counted.
  double success_rate() const;
};

/// The verdict on a trial's episodes (all of them, in index order).
TrialVerdict JudgeTrial(const std::vector<EpisodeRecord>& episodes);
/// The verdict on a rejected update.
TrialVerdict InvalidTrial();

/// What RunSteps keeps of each episode besides its outcome.
enum class EpisodeRecording {
  kOutcomeOnly,
  /// The end-effector positions of successful episodes (the online-GMM
  /// baseline refits on them).
  kSuccessfulPositions,
};

/// A trial whose episodes are stored (or were replayed).
struct TrialResult {
  TrialVerdict verdict;
  /// Its episodes in index order.
  std::vector<EpisodeRecord> episodes;
};

/// The steps of a run, as a method drives them. Implemented by the
/// application's run driver; a method gets one per call of Drive. Not
/// thread-safe (methods are single-threaded; RunSteps parallelises episodes
/// itself).
class RunSteps {
 public:
  virtual ~RunSteps() = default;
  RunSteps(const RunSteps&) = delete;
  RunSteps& operator=(const RunSteps&) = delete;
  RunSteps(RunSteps&&) = delete;
  RunSteps& operator=(RunSteps&&) = delete;

  /// The run's name, for messages.
  virtual const std::string& run() const = 0;
  virtual const OptimizeSettings& settings() const = 0;
  virtual const Gmm& base_policy() const = 0;
  /// The demonstrations the base policy was fitted to (empty unless the
  /// method needs them; see RunMethod::NeedsDemonstrations).
  virtual const std::vector<Demonstration>& demonstrations() const = 0;
  virtual const EnvironmentInfo& environment() const = 0;

  /// True when the method must stop asking for trials: a stop was
  /// requested, or a deep-evaluated policy reached the target.
  virtual bool ShouldStop() const = 0;
  /// Whether a deep-evaluated policy (the base included) reached the
  /// settings' target.
  virtual bool TargetReached() const = 0;

  /// Trial `number` with `update` (empty for methods without an update
  /// vector) and `note` (what the method records about it, e.g. which model
  /// ran; checked on resume), run with `policy`'s GMR. Returns nullopt when a
  /// stop request left episodes unrun (everything run is stored).
  /// Trials are numbered 0, 1, 2, … in the order the method runs or rejects
  /// them. @throws InvalidArgument for a number that is not the next one.
  /// @throws RunMismatchError when the stored trial differs.
  virtual std::optional<TrialResult> RunTrial(int number, const Eigen::VectorXd& update,
                                              const std::string& note, const Gmm& policy,
                                              EpisodeRecording recording) = 0;

  /// The same with any controller. `controllers` is called from the worker
  /// threads, concurrently, once per worker and trial, and only when an
  /// episode of the trial is not stored yet; one controller then runs
  /// several of the trial's episodes in an order that depends on scheduling,
  /// so its Begin must reset all per-episode state.
  virtual std::optional<TrialResult> RunTrial(int number, const Eigen::VectorXd& update,
                                              const std::string& note,
                                              const ControllerFactory& controllers,
                                              EpisodeRecording recording) = 0;

  /// Records trial `number` as rejected (no episode runs) with `why`.
  /// @throws RunMismatchError when the stored trial differs.
  virtual void RejectTrial(int number, const Eigen::VectorXd& update, const std::string& why) = 0;

  /// Deep-evaluates `policy`, the incumbent after trial `trial` (with its
  /// update vector, empty where the method has none), on the held-out
  /// episodes. False when interrupted.
  /// @throws RunMismatchError when the stored evaluation differs.
  virtual bool Evaluate(int trial, const Eigen::VectorXd& update, const Gmm& policy) = 0;

  /// Adds time the method spent on its own work (asking, telling, refits),
  /// reported in the summary.
  virtual void AddMethodTime(std::chrono::duration<double> time) = 0;
  /// The clock's monotonic time, to measure that work.
  virtual std::chrono::duration<double> Now() const = 0;

  /// Refuses to continue the stored run: `what` differs from what this build
  /// computes. @throws RunMismatchError always.
  [[noreturn]] virtual void Mismatch(const std::string& what) const = 0;

 protected:
  RunSteps() = default;
};

/// One way to improve a policy. Implementations are stateless and
/// immutable (all state of a run lives in Drive's locals), so one instance
/// serves every run and thread.
class RunMethod {
 public:
  virtual ~RunMethod() = default;
  RunMethod(const RunMethod&) = delete;
  RunMethod& operator=(const RunMethod&) = delete;
  RunMethod(RunMethod&&) = delete;
  RunMethod& operator=(RunMethod&&) = delete;

  /// Whether the method needs the demonstrations the base policy was
  /// fitted to (a run then records their fingerprint and refuses others).
  virtual bool NeedsDemonstrations() const = 0;

  /// Checks that the method can run `base` with `settings` before anything
  /// is stored. @throws InvalidArgument naming what is wrong.
  virtual void Validate(const OptimizeSettings& settings, const Gmm& base) const = 0;

  /// Runs trials from the first until the training budget is spent or
  /// steps.ShouldStop(). Returns false when interrupted by a stop request.
  virtual bool Drive(RunSteps& steps) const = 0;

  /// The policy that `evaluation` (not the base's) deep-evaluated, rebuilt
  /// from `history` bit-identically; `demonstrations` are the run's own
  /// (checked by fingerprint before), `control_period` the task's.
  /// @throws InvalidArgument when the stored record cannot be rebuilt.
  virtual Gmm PolicyOf(const RunHistory& history, const EvaluationRecord& evaluation,
                       const std::vector<Demonstration>& demonstrations,
                       std::chrono::duration<double> control_period) const = 0;

 protected:
  RunMethod() = default;
};

/// The method that runs `method`. One instance per method, alive for the
/// whole program.
const RunMethod& MethodOf(OptimizationMethod method);

}  // namespace boptgmm
