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
/// whole or not at all. Reports read through TrialStoreReader, which has no
/// way to write; the optimiser writes through TrialStore, which extends it.

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "boptgmm/application/ports/environment.h"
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
  /// (TrialStoreReader::IsRunLocked tells which).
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
  /// The cost told to the optimiser: NaN while kPending. Once kComplete the
  /// cost its episodes gave, or NaN when none of them counted (all were
  /// simulation errors: the trial was told as failed); kInvalid: NaN, or
  /// the worst cost in runs stored before that was told as failure.
  double cost = std::numeric_limits<double>::quiet_NaN();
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
  /// Why it ended: any EpisodeStatus but kRunning. Stored as
  /// ToString(reason): "success", "horizon", "left_workspace",
  /// "simulation_error"; "aborted" only among RunHistory::aborted.
  EpisodeStatus reason = EpisodeStatus::kHorizon;
  /// Control steps taken.
  int steps = 0;
  /// The task's progress joint at the end (m or rad), as the environment
  /// reports it.
  double final_progress = 0.0;
  /// The progress a success sensor measured (EpisodeOutcome::
  /// measured_progress, in the sensor's unit); NaN = not measured (no sensor,
  /// or nothing valid). Never infinite.
  double measured_progress = std::numeric_limits<double>::quiet_NaN();
  /// Wall time of the episode (s).
  double duration_seconds = 0.0;
  /// The environment's failure message, or the success sensor's reason for
  /// aborting or overruling the episode, else empty.
  std::string message;
  /// The end-effector positions in the object frame, one row per control
  /// period (N × 3), when the run keeps them (the online-GMM baseline keeps
  /// them for successful episodes, which it refits on); else empty (0 × 0).
  Eigen::MatrixXd positions;

  bool success() const { return reason == EpisodeStatus::kSuccess; }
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
  /// Aborted attempts (reason kAborted), in the order stored. They are no
  /// part of the run's result: each was run again with the same seed, and
  /// that run is in `episodes` (once stored).
  std::vector<EpisodeRecord> aborted;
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

/// Reads runs: what `runs`, `report`, `export` and `evaluate --run` need,
/// and nothing that could change the store. Not thread-safe (callers
/// serialise calls); not copyable or movable. Each public method checks its
/// arguments (throwing InvalidArgument naming the method and the offending
/// value) and then calls the private Do-method, so an implementation sees
/// only valid arguments. Every method but Describe may throw TrialStoreError.
class TrialStoreReader {
 public:
  virtual ~TrialStoreReader() = default;
  TrialStoreReader(const TrialStoreReader&) = delete;
  TrialStoreReader& operator=(const TrialStoreReader&) = delete;
  TrialStoreReader(TrialStoreReader&&) = delete;
  TrialStoreReader& operator=(TrialStoreReader&&) = delete;

  /// The run named `name`, or nullopt.
  /// @throws InvalidArgument for an invalid name (IsValidRunName).
  std::optional<RunRecord> FindRun(const std::string& name);

  /// Every run, in creation order.
  std::vector<RunRecord> ListRuns() { return DoListRuns(); }

  /// Whether some process (this one included) holds the run's lock now;
  /// false when there is no such run.
  /// @throws InvalidArgument for an invalid name.
  bool IsRunLocked(const std::string& name);

  /// Everything stored about the run.
  /// @throws InvalidArgument for an invalid name.
  /// @throws TrialStoreError kNotFound, kCorrupt.
  RunHistory LoadHistory(const std::string& run);

  /// Where the store is, for messages (e.g. its path); never empty (the
  /// contract suite checks it: there is no argument to check here).
  std::string Describe() const { return DoDescribe(); }

 protected:
  TrialStoreReader() = default;

 private:
  virtual std::optional<RunRecord> DoFindRun(const std::string& name) = 0;
  virtual std::vector<RunRecord> DoListRuns() = 0;
  virtual bool DoIsRunLocked(const std::string& name) = 0;
  virtual RunHistory DoLoadHistory(const std::string& run) = 0;
  virtual std::string DoDescribe() const = 0;
};

/// Keeps runs: the reader plus the writes. One instance is one writer.
/// Mutating methods leave the store unchanged when they throw.
///
/// The contract is checked here, once: each public method checks its
/// arguments before calling its Do-method, and the checks that need stored
/// values (an episode's index against its owner's planned episodes, a
/// completion against the stored status and episodes) are the protected
/// Check* functions, which a Do-method calls with what it read inside its
/// transaction. Implementations add no checks of their own.
class TrialStore : public TrialStoreReader {
 public:
  /// Stores a new run with status kRunning and updated_utc = created_utc.
  /// @throws InvalidArgument for an invalid name, an empty kind, an empty
  ///         configuration or one that repeats a key, or no base policy.
  /// @throws TrialStoreError kExists when the name is taken.
  void CreateRun(const RunDefinition& run);

  /// Takes the run's write lock for as long as the returned handle lives.
  /// @throws InvalidArgument for an invalid name.
  /// @throws TrialStoreError kLocked (naming the holder's pid and host when
  ///         known) when another live process holds it, kNotFound when there
  ///         is no such run.
  std::unique_ptr<RunLock> LockRun(const std::string& name);

  /// Records the run's status, its accumulated wall time (s) and why it
  /// stopped; updated_utc becomes the store's clock's time.
  /// @throws InvalidArgument for an invalid name, a status outside RunStatus
  ///         or wall_seconds that is negative or not finite.
  /// @throws TrialStoreError kNotFound.
  void SetRunStatus(const std::string& name, RunStatus status, double wall_seconds,
                    const std::string& message);

  /// Stores a new trial: kPending (cost NaN) or, for a rejected update,
  /// kInvalid (cost NaN or finite).
  /// successes must be 0 (it is set by CompleteTrial).
  /// @throws InvalidArgument for an invalid name, a negative number or
  ///         episode count, a status other than those two, successes != 0, a
  ///         cost that breaks the rule above, or an update entry that is not
  ///         finite.
  /// @throws TrialStoreError kExists when the number is taken, kNotFound
  ///         without the run.
  void AddTrial(const std::string& run, const TrialRecord& trial);

  /// Marks a pending trial complete with its outcome.
  /// `cost` is NaN for a trial told as failed (none of its episodes counted).
  /// @throws InvalidArgument for an invalid name, a negative number,
  ///         successes outside [0, the trial's episodes], an infinite cost,
  ///         or a trial that is not pending.
  /// @throws TrialStoreError kNotFound.
  void CompleteTrial(const std::string& run, int number, int successes, double cost);

  /// Stores a new deep evaluation (kPending, successes 0).
  /// @throws InvalidArgument for an invalid name, a negative number, episode
  ///         or training-episode count, a trial below -1, another status,
  ///         successes != 0, or an update entry that is not finite.
  /// @throws TrialStoreError kExists, kNotFound.
  void AddEvaluation(const std::string& run, const EvaluationRecord& evaluation);

  /// Marks a pending evaluation complete.
  /// @throws InvalidArgument for an invalid name, a negative number,
  ///         successes outside [0, the evaluation's episodes], or an
  ///         evaluation that is not pending.
  /// @throws TrialStoreError kNotFound.
  void CompleteEvaluation(const std::string& run, int number, int successes);

  /// Stores one finished episode (committed before returning).
  /// @throws InvalidArgument for an invalid name, a set outside EpisodeSet, a
  ///         negative owner, index or step count, an index not below the
  ///         owner's planned episodes, a reason that is not an end reason
  ///         (kRunning or outside EpisodeStatus), a final progress that is
  ///         not finite, a measured progress that is infinite, a duration
  ///         that is negative or not finite, or
  ///         positions that are not N x 3 (or empty) and finite.
  /// @throws TrialStoreError kExists when (set, owner, index) is stored
  ///         already, kNotFound when its trial or evaluation is not.
  void AddEpisode(const std::string& run, const EpisodeRecord& episode);

  /// Stores one aborted attempt of an episode (reason kAborted: the robot
  /// was lost, halted or faulted), committed before returning, so that a
  /// report shows every attempt a real cell made. final_progress may be NaN
  /// (unknown when the robot vanished); positions must be empty.
  /// @throws InvalidArgument as AddEpisode, for a reason other than
  ///         kAborted, for positions, or when the episode itself is stored
  ///         already (an attempt after the result is a caller's bug).
  /// @throws TrialStoreError kNotFound when its trial or evaluation is not
  ///         stored.
  void AddAbortedEpisode(const std::string& run, const EpisodeRecord& episode);

 protected:
  TrialStore() = default;

  /// For DoAddEpisode: throws InvalidArgument unless the episode's index is
  /// below `planned`, the stored episode count of its trial or evaluation.
  static void CheckEpisodeFitsOwner(const std::string& run, const EpisodeRecord& episode,
                                    int planned);
  /// For DoAddAbortedEpisode: throws InvalidArgument when the episode is
  /// stored already (`stored`).
  static void CheckAbortedEpisodeNotStored(const std::string& run, const EpisodeRecord& episode,
                                           bool stored);
  /// For DoCompleteTrial: throws InvalidArgument unless the stored trial is
  /// pending and `successes` <= its stored episodes.
  static void CheckTrialCompletable(const std::string& run, int number, int successes,
                                    TrialStatus stored_status, int stored_episodes);
  /// For DoCompleteEvaluation: as CheckTrialCompletable, for an evaluation.
  static void CheckEvaluationCompletable(const std::string& run, int number, int successes,
                                         EvaluationStatus stored_status, int stored_episodes);

 private:
  virtual void DoCreateRun(const RunDefinition& run) = 0;
  virtual std::unique_ptr<RunLock> DoLockRun(const std::string& name) = 0;
  virtual void DoSetRunStatus(const std::string& name, RunStatus status, double wall_seconds,
                              const std::string& message) = 0;
  virtual void DoAddTrial(const std::string& run, const TrialRecord& trial) = 0;
  virtual void DoCompleteTrial(const std::string& run, int number, int successes,
                               double cost) = 0;
  virtual void DoAddEvaluation(const std::string& run, const EvaluationRecord& evaluation) = 0;
  virtual void DoCompleteEvaluation(const std::string& run, int number, int successes) = 0;
  virtual void DoAddEpisode(const std::string& run, const EpisodeRecord& episode) = 0;
  virtual void DoAddAbortedEpisode(const std::string& run, const EpisodeRecord& episode) = 0;
};

/// True when `name` is a valid run name (1–64 of [A-Za-z0-9_.-]).
bool IsValidRunName(std::string_view name);

/// The inverse of ToString(EpisodeStatus) for an end reason: "success",
/// "horizon", "left_workspace", "simulation_error".
/// @throws InvalidArgument for any other text ("running" included).
EpisodeStatus EpisodeReasonFromString(std::string_view text);

}  // namespace boptgmm
