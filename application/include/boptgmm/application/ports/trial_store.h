#pragma once
/// @file
/// The port that keeps optimisation runs: their configuration and base
/// policy, every trial, every episode and every deep evaluation, written as
/// they happen so that an interrupted run can be resumed without losing or
/// repeating an episode.
///
/// Records are plain values in domain types. A run is named by the user;
/// trials, evaluations and episodes are numbered within their run from 0.
/// Every mutating call is atomic and durable when it returns (the SQLite
/// adapter commits it): after a crash the store holds each record either
/// whole or not at all.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/gmm.h"

namespace boptgmm {

/// A run's configuration as ordered (key, value) text pairs, canonical so
/// that two configurations can be compared entry by entry and the difference
/// shown to the user. Keys are unique; numbers are written so that they read
/// back bit-identically (%.17g for doubles).
using RunConfiguration = std::vector<std::pair<std::string, std::string>>;

/// Where a run stands.
enum class RunStatus {
  /// Created and not yet stopped: being written now, or its process died
  /// (TrialStore::IsRunLocked tells which).
  kRunning,
  /// Stopped on request (Ctrl-C) or by an error; it can be resumed.
  kInterrupted,
  /// Reached its budget or target; resuming it does nothing.
  kFinished,
};

/// "running", "interrupted", "finished".
std::string_view ToString(RunStatus status);
/// The inverse of ToString. @throws InvalidArgument for any other text.
RunStatus RunStatusFromString(std::string_view text);

/// What a run is, as created.
struct RunDefinition {
  /// Unique within a store; 1–64 characters of [A-Za-z0-9_.-].
  std::string name;
  /// The run seed every random stream of the run derives from.
  std::uint64_t seed = 0;
  /// "bopt" or "online-gmm" (the baseline), for listings.
  std::string kind;
  /// The full configuration, canonical (see RunConfiguration).
  RunConfiguration configuration;
  /// The policy the run starts from, over [s, ṡ]; stored bit-exactly.
  /// Always set in a stored run (CreateRun refuses nullopt); optional only
  /// because Gmm has no default value.
  std::optional<Gmm> base_policy;
  /// bopt-gmm's version that created the run.
  std::string software_version;
  /// Creation time, ISO 8601 UTC ("2026-12-14T07:00:00Z").
  std::string created_utc;
};

/// A stored run.
struct RunRecord {
  RunDefinition definition;
  RunStatus status = RunStatus::kRunning;
  /// Wall time spent running it, summed over every process that worked on it
  /// (seconds), as last recorded by SetRunStatus.
  double wall_seconds = 0.0;
  /// Why it stopped (the error or "interrupted by the user"), else empty.
  std::string status_message;
  /// When the status last changed, ISO 8601 UTC.
  std::string updated_utc;
};

/// How a trial stands.
enum class TrialStatus {
  /// Asked and stored; its episodes may be partly stored.
  kPending,
  /// Every episode stored and the cost told.
  kComplete,
  /// The update was rejected (e.g. it makes a covariance invalid): no episode
  /// was run and the optimiser was told the worst cost.
  kInvalid,
};

/// "pending", "complete", "invalid".
std::string_view ToString(TrialStatus status);
/// The inverse of ToString. @throws InvalidArgument for any other text.
TrialStatus TrialStatusFromString(std::string_view text);

/// One try of one update vector (bopt), or one refit batch (online-gmm).
struct TrialRecord {
  /// 0, 1, 2, … in the order asked.
  int number = 0;
  /// The update vector in box units, bit-exact (empty for online-gmm).
  Eigen::VectorXd update;
  TrialStatus status = TrialStatus::kPending;
  /// Episodes the trial runs (planned; the stored ones are EpisodeRecords).
  int episodes = 0;
  /// Successful episodes (0 until complete).
  int successes = 0;
  /// The cost told to the optimiser, 1 − successes / counted episodes; NaN
  /// until complete, and for a trial told as failed (an invalid update, or no
  /// episode counted because all ended in a simulation error).
  double cost = 0.0;
  /// Why the update was invalid, else empty.
  std::string message;
};

/// Which set an episode belongs to.
enum class EpisodeSet {
  /// Counted against the run's training-episode budget; owner = trial number.
  kTraining,
  /// A deep evaluation; owner = evaluation number.
  kEvaluation,
};

/// "training", "evaluation".
std::string_view ToString(EpisodeSet set);

/// One stored episode.
struct EpisodeRecord {
  EpisodeSet set = EpisodeSet::kTraining;
  /// The trial or evaluation it belongs to.
  int owner = 0;
  /// Its index within the owner, 0 ≤ index < the owner's episodes.
  int index = 0;
  /// The episode seed given to Environment::Reset.
  std::uint64_t seed = 0;
  /// ToString(EpisodeStatus): "success", "horizon", "left_workspace",
  /// "simulation_error".
  std::string reason;
  /// Control steps taken.
  int steps = 0;
  /// The task's progress joint at the end (m or rad).
  double final_progress = 0.0;
  /// Wall time of the episode (s).
  double duration_seconds = 0.0;
  /// The environment's failure message, else empty.
  std::string message;
  /// The end-effector positions in the object frame, one row per control
  /// period (N × 3), when the run keeps them (the online-GMM baseline keeps
  /// them for successful episodes, which it refits on); else empty (0 × 0).
  Eigen::MatrixXd positions;

  bool success() const { return reason == "success"; }
};

/// How a deep evaluation stands.
enum class EvaluationStatus { kPending, kComplete };

/// "pending", "complete".
std::string_view ToString(EvaluationStatus status);
/// The inverse of ToString. @throws InvalidArgument for any other text.
EvaluationStatus EvaluationStatusFromString(std::string_view text);

/// A deep evaluation of the base policy (number 0) or of an incumbent, on the
/// run's held-out episode seeds.
struct EvaluationRecord {
  /// 0, 1, 2, … in order.
  int number = 0;
  /// The trial after which the incumbent changed; −1 for the base policy.
  int trial = -1;
  /// The incumbent's update vector in box units (empty for the base policy
  /// and for online-gmm).
  Eigen::VectorXd update;
  /// Training episodes stored when the evaluation was started: the x axis of
  /// the learning curve.
  int training_episodes = 0;
  /// Episodes it runs (planned).
  int episodes = 0;
  /// Successful episodes (0 until complete).
  int successes = 0;
  EvaluationStatus status = EvaluationStatus::kPending;
};

/// Everything stored about one run, as loaded for resume and reports.
struct RunHistory {
  RunRecord run;
  /// In number order.
  std::vector<TrialRecord> trials;
  /// In number order.
  std::vector<EvaluationRecord> evaluations;
  /// Ordered by (set, owner, index).
  std::vector<EpisodeRecord> episodes;
};

/// The store refused or failed. what() names the store (its path), the run
/// when one is involved, and what to do.
class TrialStoreError : public ExternalError {
 public:
  enum class Kind {
    /// Another connection holds the database past the busy timeout.
    kBusy,
    /// The file is not a database, fails the integrity check, or holds
    /// records that do not decode.
    kCorrupt,
    /// Written by a newer bopt-gmm (schema version above ours).
    kNewerSchema,
    /// The file or its directory cannot be written.
    kReadOnly,
    /// The disk (or quota) is full.
    kFull,
    /// Another live process holds the run's lock.
    kLocked,
    /// No run of that name, or no such trial/evaluation.
    kNotFound,
    /// A run of that name exists already, or a record with that number.
    kExists,
    /// Any other I/O failure.
    kIo,
  };
  TrialStoreError(Kind kind, const std::string& message) : ExternalError(message), kind_(kind) {}
  Kind kind() const { return kind_; }

 private:
  Kind kind_;
};

/// Held while a process writes a run; released by its destructor or by the
/// death of the process (a crash never leaves a run locked).
class RunLock {
 public:
  virtual ~RunLock() = default;
  RunLock(const RunLock&) = delete;
  RunLock& operator=(const RunLock&) = delete;
  RunLock(RunLock&&) = delete;
  RunLock& operator=(RunLock&&) = delete;

 protected:
  RunLock() = default;
};

/// Keeps runs. One instance is one writer; it is not thread-safe (callers
/// serialise calls). Not copyable or movable. Every method may throw
/// TrialStoreError; mutating methods leave the store unchanged when they do.
class TrialStore {
 public:
  virtual ~TrialStore() = default;
  TrialStore(const TrialStore&) = delete;
  TrialStore& operator=(const TrialStore&) = delete;
  TrialStore(TrialStore&&) = delete;
  TrialStore& operator=(TrialStore&&) = delete;

  /// Stores a new run with status kRunning.
  /// @throws InvalidArgument for an invalid name, an empty configuration or
  ///         no base policy.
  /// @throws TrialStoreError kExists when the name is taken.
  void CreateRun(const RunDefinition& run);

  /// The run named `name`, or nullopt.
  std::optional<RunRecord> FindRun(const std::string& name) { return DoFindRun(name); }

  /// Every run, in creation order.
  std::vector<RunRecord> ListRuns() { return DoListRuns(); }

  /// Takes the run's write lock for as long as the returned handle lives.
  /// @throws TrialStoreError kLocked (naming the holder's pid and host when
  ///         known) when another live process holds it, kNotFound when there
  ///         is no such run.
  std::unique_ptr<RunLock> LockRun(const std::string& name) { return DoLockRun(name); }

  /// Whether some process (this one included) holds the run's lock now.
  bool IsRunLocked(const std::string& name) { return DoIsRunLocked(name); }

  /// Records the run's status, its accumulated wall time and why it stopped.
  void SetRunStatus(const std::string& name, RunStatus status, double wall_seconds,
                    const std::string& message) {
    DoSetRunStatus(name, status, wall_seconds, message);
  }

  /// Stores a new trial (normally kPending; kInvalid for a rejected update).
  /// @throws TrialStoreError kExists when the number is taken, kNotFound
  ///         without the run.
  void AddTrial(const std::string& run, const TrialRecord& trial) { DoAddTrial(run, trial); }

  /// Marks a pending trial complete with its outcome: the cost told to the
  /// optimiser, or NaN for a trial told as failed because none of its
  /// episodes counted (then with 0 successes).
  /// @throws InvalidArgument when successes are negative or exceed episodes,
  ///         the cost is infinite, or NaN with successes.
  /// @throws TrialStoreError kNotFound.
  void CompleteTrial(const std::string& run, int number, int successes, double cost);

  /// Stores a new deep evaluation (kPending).
  void AddEvaluation(const std::string& run, const EvaluationRecord& evaluation) {
    DoAddEvaluation(run, evaluation);
  }

  /// Marks a pending evaluation complete.
  void CompleteEvaluation(const std::string& run, int number, int successes) {
    DoCompleteEvaluation(run, number, successes);
  }

  /// Stores one finished episode (committed before returning).
  /// @throws TrialStoreError kExists when (set, owner, index) is stored
  ///         already, kNotFound when its trial or evaluation is not.
  void AddEpisode(const std::string& run, const EpisodeRecord& episode) {
    DoAddEpisode(run, episode);
  }

  /// Everything stored about the run.
  /// @throws TrialStoreError kNotFound, kCorrupt.
  RunHistory LoadHistory(const std::string& run) { return DoLoadHistory(run); }

  /// Where the store is, for messages (e.g. its path).
  std::string Describe() const { return DoDescribe(); }

 protected:
  TrialStore() = default;

 private:
  virtual void DoCreateRun(const RunDefinition& run) = 0;
  virtual std::optional<RunRecord> DoFindRun(const std::string& name) = 0;
  virtual std::vector<RunRecord> DoListRuns() = 0;
  virtual std::unique_ptr<RunLock> DoLockRun(const std::string& name) = 0;
  virtual bool DoIsRunLocked(const std::string& name) = 0;
  virtual void DoSetRunStatus(const std::string& name, RunStatus status, double wall_seconds,
                              const std::string& message) = 0;
  virtual void DoAddTrial(const std::string& run, const TrialRecord& trial) = 0;
  virtual void DoCompleteTrial(const std::string& run, int number, int successes,
                               double cost) = 0;
  virtual void DoAddEvaluation(const std::string& run, const EvaluationRecord& evaluation) = 0;
  virtual void DoCompleteEvaluation(const std::string& run, int number, int successes) = 0;
  virtual void DoAddEpisode(const std::string& run, const EpisodeRecord& episode) = 0;
  virtual RunHistory DoLoadHistory(const std::string& run) = 0;
  virtual std::string DoDescribe() const = 0;
};

/// True when `name` is a valid run name (1–64 of [A-Za-z0-9_.-]).
bool IsValidRunName(std::string_view name);

}  // namespace boptgmm
