#pragma once
/// @file
/// Use-case: what stored optimisation runs achieved, in the paper's terms —
/// base and incumbent success on the held-out deep-evaluation episodes with
/// Wilson 95 % intervals, the training episodes until the incumbent first
/// reached 80 %, the learning curve — as plain values that renderers (table,
/// CSV, JSON, SVG) turn into text.
///
/// The report functions are pure: they read a RunHistory and never touch a
/// store. ReportRuns() and ListRuns() do the loading.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "boptgmm/application/episodes.h"
#include "boptgmm/application/ports/trial_store.h"

namespace boptgmm {

/// The success rate a report quotes first: episodes_to_80 is the training
/// episode count at which a deep-evaluated incumbent first reached it.
inline constexpr double kReportTargetSuccess = 0.8;

/// A success count out of a number of episodes.
struct SuccessEstimate {
  int successes = 0;
  int episodes = 0;
  /// successes / episodes (0 when there are none).
  double rate = 0.0;
  /// Wilson 95 % score interval of the rate.
  ProportionInterval interval;
};

/// successes / episodes with its Wilson 95 % interval.
/// @throws InvalidArgument when successes > episodes or either is negative.
SuccessEstimate EstimateSuccess(int successes, int episodes);

/// One complete deep evaluation: a point of the learning curve.
struct CurvePoint {
  /// EvaluationRecord::number (0 = the base policy).
  int evaluation = 0;
  /// The trial after which the incumbent changed; −1 for the base policy.
  int trial = -1;
  /// Training episodes stored when the evaluation started (the x axis).
  int training_episodes = 0;
  SuccessEstimate success;
};

/// The policy a run currently stands by: its last complete deep evaluation
/// numbered ≥ 1, or the base policy (evaluation 0) when there is none.
struct IncumbentSummary {
  /// EvaluationRecord::number; 0 when the incumbent is still the base policy.
  int evaluation = 0;
  /// The trial it came from; −1 for the base policy.
  int trial = -1;
  /// Its update vector in box units (empty for the base policy and online-gmm).
  Eigen::VectorXd update;
  /// Training episodes stored when its evaluation started.
  int training_episodes = 0;
  SuccessEstimate success;
};

/// How many trials stand how.
struct TrialCounts {
  int complete = 0;
  int invalid = 0;
  int pending = 0;
  int total() const { return complete + invalid + pending; }
};

/// Everything a report says about one run.
struct RunReport {
  std::string name;
  /// "bopt" or "online-gmm".
  std::string kind;
  RunStatus status = RunStatus::kRunning;
  /// Whether some process held the run's lock when it was read.
  bool locked = false;
  /// RunRecord::status_message (why it stopped), else empty.
  std::string status_message;
  /// The configuration's "task" and "update" entries, empty when absent.
  std::string task;
  std::string update;
  std::uint64_t seed = 0;
  std::string created_utc;
  std::string updated_utc;
  std::string software_version;
  RunConfiguration configuration;

  /// The base policy's deep evaluation (number 0) once complete.
  std::optional<SuccessEstimate> base;
  /// Absent only while no deep evaluation is complete.
  std::optional<IncumbentSummary> incumbent;
  /// Training episodes stored when the first complete deep evaluation with a
  /// success rate ≥ kReportTargetSuccess started (0 when the base policy
  /// already reached it); absent when none did.
  std::optional<int> episodes_to_80;

  /// Training episodes stored (the budget counts these; deep-evaluation
  /// episodes are counted separately).
  int training_episodes = 0;
  /// The configuration's "episodes" entry, when present and an integer > 0.
  std::optional<int> training_budget;
  /// The configuration's "eval_episodes" (per trial) and
  /// "deep_eval_episodes" entries, when present and integers.
  std::optional<int> eval_episodes;
  std::optional<int> deep_eval_episodes;
  TrialCounts trials;
  /// Aborted episode attempts stored (the robot was lost, halted or
  /// faulted; each was run again and counts only then).
  int aborted_episodes = 0;
  /// Stored episodes (training and deep evaluation, aborted attempts left
  /// out) whose success a success sensor judged: a measured_progress that is
  /// not NaN. 0 for a run without a sensor.
  int sensed_episodes = 0;
  /// Deep evaluations stored (complete or not), the base included.
  int evaluations = 0;
  int evaluations_complete = 0;
  /// RunRecord::wall_seconds (s).
  double wall_seconds = 0.0;
  /// Every complete deep evaluation, in number order (pending ones are left
  /// out: their count is not a success rate yet).
  std::vector<CurvePoint> curve;

  /// The stored trials and deep evaluations themselves, so that two runs can
  /// be compared record by record.
  std::vector<TrialRecord> trial_records;
  std::vector<EvaluationRecord> evaluation_records;

  /// "running" when kRunning and locked, "stopped unexpectedly" when kRunning
  /// but no process holds it (its process died), else ToString(status).
  std::string StatusText() const;
  /// training_episodes / training_budget, when the budget is known.
  std::optional<double> Progress() const;
};

/// The report of one run from its history. `locked` is
/// TrialStore::IsRunLocked at the time the history was read.
/// @throws InvalidArgument when a stored count is inconsistent (successes
///         above episodes, a negative count).
RunReport MakeRunReport(const RunHistory& history, bool locked);

/// One line of `bopt-gmm runs`.
struct RunListing {
  std::string name;
  std::string kind;
  /// RunReport::StatusText().
  std::string status;
  std::string task;
  int training_episodes = 0;
  std::optional<int> training_budget;
  /// training_episodes / training_budget, when the budget is known.
  std::optional<double> progress;
  TrialCounts trials;
  /// The incumbent's deep-evaluated success, once the base is evaluated.
  std::optional<SuccessEstimate> incumbent_success;
  /// The incumbent's evaluation number (0 = still the base policy).
  int incumbent_evaluation = 0;
};

/// The listing line of a report.
RunListing MakeRunListing(const RunReport& report);

/// Reports of the runs named `names` (in that order), or of every run in
/// creation order when `names` is empty.
/// @throws TrialStoreError kNotFound naming the first unknown run and listing
///         the known ones; whatever the store throws.
std::vector<RunReport> ReportRuns(TrialStoreReader& store, const std::vector<std::string>& names);

/// The listing of every run in the store, in creation order.
/// @throws whatever the store throws.
std::vector<RunListing> ListRuns(TrialStoreReader& store);

}  // namespace boptgmm
