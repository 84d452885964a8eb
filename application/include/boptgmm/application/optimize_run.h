#pragma once
/// @file
/// Use-case: optimise a policy on a task, storing every episode as it ends,
/// and resume a stored run exactly where it stopped.
///
/// A run is a fixed sequence of steps, each a pure function of the settings,
/// the base policy (and demonstrations) and the outcomes of the episodes
/// before it: deep-evaluate the base policy; then per trial n ask the
/// optimiser, apply the update to the base GMM, run the trial's episodes and
/// tell the cost; whenever the optimiser's recommendation moves, deep-evaluate
/// it. Resuming replays that sequence against the stored history: stored
/// steps are checked and taken as they are, missing ones are performed. So a
/// resumed simulated run is bit-identical to one never interrupted, and no
/// stored episode is run twice.

#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "boptgmm/application/optimize_settings.h"
#include "boptgmm/application/ports/cell_operator.h"
#include "boptgmm/application/ports/environment.h"
#include "boptgmm/application/ports/parallel_executor.h"
#include "boptgmm/application/ports/run_events.h"
#include "boptgmm/application/ports/success_sensor.h"
#include "boptgmm/application/ports/trial_store.h"
#include "boptgmm/domain/demonstration.h"
#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/gmm.h"

namespace boptgmm {

/// A run cannot be continued as requested: its stored configuration or base
/// policy differs from the request (the message lists every difference), or
/// its history does not match what this build computes.
class RunMismatchError : public Error {
 public:
  using Error::Error;
};

/// What to run.
struct OptimizeRequest {
  /// The run's name (IsValidRunName).
  std::string run;
  OptimizeSettings settings;
  /// The policy to improve, over [s, ṡ] with |S| = 3 (required; optional
  /// only because Gmm has no default value).
  std::optional<Gmm> base_policy;
  /// kOnlineGmm: the demonstrations the base policy was fitted to (each
  /// refit uses them with the successful rollouts). Unused by kBayesian.
  std::vector<Demonstration> demonstrations;
  /// Recorded with the settings (e.g. where the base policy came from);
  /// part of the configuration a resume must match.
  RunConfiguration extra;
  /// bopt-gmm's version, recorded with a new run.
  std::string software_version;
};

/// How a call ended.
enum class RunEnding {
  /// The budget or the target was reached in this call.
  kFinished,
  /// The run had finished before this call; nothing was done.
  kAlreadyFinished,
  /// A stop was requested; everything run so far is stored.
  kInterrupted,
};

/// "finished", "already finished", "interrupted".
const char* ToString(RunEnding ending);

/// What a call did and where the run stands (as Ceres' Solver::Summary).
struct OptimizeSummary {
  RunEnding ending = RunEnding::kFinished;
  std::string run;
  /// The run's settings (stored ones on resume).
  OptimizeSettings settings;
  /// True when the run existed before this call.
  bool resumed = false;
  /// Trials stored (pending and invalid ones included) and training
  /// episodes stored.
  int trials = 0;
  int training_episodes = 0;
  /// Episodes this call ran (training and evaluation).
  int episodes_run = 0;
  /// Episode attempts this call aborted (robot lost, halted or faulted) and
  /// stored apart; each was run again (or is left for the resume).
  int episodes_aborted = 0;
  /// The base policy's deep evaluation and the latest complete one of an
  /// incumbent, when they exist.
  std::optional<EvaluationRecord> base;
  std::optional<EvaluationRecord> incumbent;
  /// Wall time of the run over all calls, and of this call.
  double wall_seconds = 0.0;
  double call_seconds = 0.0;
  /// Time this call spent in the method's own work: the optimiser (ask,
  /// tell, applying updates) or, for kOnlineGmm, refits.
  double optimizer_seconds = 0.0;
  /// Why it ended, one line.
  std::string message;

  /// The incumbent's evaluation, or the base's while there is none.
  const std::optional<EvaluationRecord>& latest() const { return incumbent ? incumbent : base; }

  /// A few lines for a person: the ending, counts, base and incumbent
  /// success with 95 % Wilson intervals, how to rerun the held-out episodes,
  /// and the times.
  std::string Report() const;
};

/// The ports a run drives. All must outlive the OptimizeRun.
struct OptimizePorts {
  TrialStore& store;
  const EnvironmentFactory& environments;
  ParallelExecutor& executor;
  const Clock& clock;
  const StopRequest& stop;
  ProgressSink& progress;
  /// The person at the cell(s), asked to reset scenes and after an aborted
  /// episode; null: an aborted episode stops the run (resumable), and a task
  /// whose scene a person resets cannot run.
  CellOperator* cell_operator = nullptr;
  /// Makes the success sensor of each worker (cell), which then judges every
  /// episode instead of the environment (RunEpisode) and whose progress is
  /// stored with it (EpisodeRecord::measured_progress); null: the
  /// environment judges its episodes.
  const SuccessSensorFactory* sensors = nullptr;
};

/// Runs and resumes optimisation runs. Not copyable or movable.
class OptimizeRun {
 public:
  explicit OptimizeRun(OptimizePorts ports) : ports_(ports) {}
  OptimizeRun(const OptimizeRun&) = delete;
  OptimizeRun& operator=(const OptimizeRun&) = delete;

  /// Starts `request.run`; when the store already has a run of that name
  /// with the same configuration and base policy, continues it instead. A
  /// stop already requested when a new run would be created stores nothing
  /// and returns kInterrupted.
  /// @throws InvalidArgument for invalid settings, run name, or a base
  ///         policy whose state dimension is not 3 (nothing is stored).
  /// @throws RunMismatchError when the stored run differs from the request.
  /// @throws TrialStoreError (kLocked when another process writes the run)
  ///         and other ExternalErrors from the task; the run is then marked
  ///         interrupted with the error's message (when the store still
  ///         works) and can be resumed.
  OptimizeSummary Run(const OptimizeRequest& request);

  /// Continues the stored run `run` with its stored settings and base
  /// policy. `demonstrations` are needed for kOnlineGmm runs and must be the
  /// ones the run started with (checked by fingerprint).
  /// @throws TrialStoreError kNotFound without such a run; otherwise as Run.
  OptimizeSummary Resume(const std::string& run,
                         const std::vector<Demonstration>& demonstrations = {});

 private:
  OptimizeSummary Continue(const RunRecord& record, const std::vector<Demonstration>& demos,
                           bool resumed);

  OptimizePorts ports_;
};

/// The number of a stored run's incumbent: its last complete deep evaluation
/// (0, the base policy, when no incumbent has been evaluated).
int IncumbentEvaluation(const RunHistory& history);

/// The policy a stored run deep-evaluated as evaluation `number`: the base
/// policy for the base evaluation; for kBayesian the base with the stored
/// update applied; for kOnlineGmm the refit after the evaluation's batch,
/// rebuilt bit-identically from the stored rollouts and `demonstrations`
/// (the run's own, checked by fingerprint) with `control_period` between
/// rollout samples.
/// @throws InvalidArgument when the run has no such evaluation.
/// @throws RunMismatchError for other demonstrations than the run's.
Gmm PolicyOfEvaluation(const RunHistory& history, int number,
                       const std::vector<Demonstration>& demonstrations,
                       std::chrono::duration<double> control_period);

/// A fingerprint of demonstrations' exact values (64-bit FNV-1a, hex), which
/// a kOnlineGmm run records to refuse resuming on other demonstrations.
std::string DemonstrationFingerprint(const std::vector<Demonstration>& demonstrations);

}  // namespace boptgmm
