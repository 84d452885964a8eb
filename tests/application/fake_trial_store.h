#pragma once
// An in-memory TrialStore with the port's full semantics, for use-case tests
// and as the reference implementation in the TrialStore contract suite
// (tests/contracts/trial_store_contract.h).

#include <atomic>
#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "boptgmm/application/ports/run_events.h"
#include "boptgmm/application/ports/trial_store.h"

namespace boptgmm::testing {

/// A Clock that shows a set time: `utc` as the wall time, and a monotonic
/// time that advances 1 ms per call. Thread-safe for reads; set `utc` before
/// sharing it.
class FakeClock final : public Clock {
 public:
  FakeClock() = default;
  std::string utc = "2026-12-14T08:00:00Z";

 private:
  std::chrono::duration<double> DoMonotonic() const override {
    return std::chrono::duration<double>(static_cast<double>(ticks_.fetch_add(1)) * 1e-3);
  }
  std::string DoUtcTimestamp() const override { return utc; }
  mutable std::atomic<long> ticks_{0};
};

/// Keeps runs in memory. Matches the SQLite store's behaviour through the
/// port, plus knobs for tests:
///  - fail_next_write: the next mutating call (CreateRun, SetRunStatus,
///    AddTrial, CompleteTrial, AddEvaluation, CompleteEvaluation, AddEpisode)
///    throws TrialStoreError of that kind and changes nothing; then it resets.
///  - foreign_locks: runs held by "another process" (LockRun throws kLocked,
///    IsRunLocked is true), to test what a second writer sees.
///  - clock: the FakeClock whose `utc` SetRunStatus records as updated_utc
///    (unless the store was given another Clock).
/// The port (TrialStore's public methods) checks every argument; this class
/// checks nothing itself.
class InMemoryTrialStore final : public TrialStore {
 public:
  explicit InMemoryTrialStore(std::string name = "in-memory trial store")
      : name_(std::move(name)), locks_(std::make_shared<std::set<std::string>>()) {}
  /// A store that takes its times from `time_source` (which must outlive it)
  /// instead of its own `clock`.
  InMemoryTrialStore(std::string name, const Clock& time_source)
      : name_(std::move(name)),
        locks_(std::make_shared<std::set<std::string>>()),
        time_source_(&time_source) {}

  std::optional<TrialStoreError::Kind> fail_next_write;
  std::set<std::string> foreign_locks;
  /// The store's own clock, used unless one was given at construction.
  FakeClock clock;

  /// Mutating calls made, failed ones included.
  int mutating_calls() const { return mutating_calls_; }
  /// Mutating calls that changed the store.
  int committed_writes() const { return committed_writes_; }
  /// Episodes stored in `run` (0 without the run), for quick assertions.
  int episode_count(const std::string& run) const {
    const auto it = FindState(run);
    return it == nullptr ? 0 : static_cast<int>(it->episodes.size());
  }

 private:
  using EpisodeKey = std::tuple<int, int, int>;  // (set, owner, index)

  struct RunState {
    RunRecord record;
    std::map<int, TrialRecord> trials;
    std::map<int, EvaluationRecord> evaluations;
    std::map<EpisodeKey, EpisodeRecord> episodes;
    std::vector<EpisodeRecord> aborted;
  };

  // Releases by erasing the name from a set shared with the store, so a lock
  // that outlives its store stays harmless.
  class Lock final : public RunLock {
   public:
    Lock(std::shared_ptr<std::set<std::string>> locks, std::string name)
        : locks_(std::move(locks)), name_(std::move(name)) {}
    ~Lock() override { locks_->erase(name_); }

   private:
    std::shared_ptr<std::set<std::string>> locks_;
    std::string name_;
  };

  [[noreturn]] void Fail(TrialStoreError::Kind kind, const std::string& detail) const {
    throw TrialStoreError(kind, name_ + ": " + detail);
  }

  // Counts the call and throws the injected failure, if any, before anything changes.
  void BeginWrite() {
    ++mutating_calls_;
    if (fail_next_write) {
      const TrialStoreError::Kind kind = *fail_next_write;
      fail_next_write.reset();
      Fail(kind, "injected failure (fail_next_write)");
    }
  }

  const RunState* FindState(const std::string& name) const {
    for (const RunState& state : runs_) {
      if (state.record.definition.name == name) return &state;
    }
    return nullptr;
  }

  RunState& State(const std::string& name) {
    for (RunState& state : runs_) {
      if (state.record.definition.name == name) return state;
    }
    Fail(TrialStoreError::Kind::kNotFound,
         "no run named '" + name + "'; list the runs to see which exist");
  }

  void DoCreateRun(const RunDefinition& run) override {
    BeginWrite();
    if (FindState(run.name) != nullptr) {
      Fail(TrialStoreError::Kind::kExists,
           "a run named '" + run.name + "' exists already; choose another name or resume it");
    }
    RunState state{RunRecord{run, RunStatus::kRunning, 0.0, "", run.created_utc}, {}, {}, {}, {}};
    runs_.push_back(std::move(state));
    ++committed_writes_;
  }

  std::optional<RunRecord> DoFindRun(const std::string& name) override {
    const RunState* state = FindState(name);
    if (state == nullptr) return std::nullopt;
    return state->record;
  }

  std::vector<RunRecord> DoListRuns() override {
    std::vector<RunRecord> records;
    for (const RunState& state : runs_) records.push_back(state.record);
    return records;
  }

  std::unique_ptr<RunLock> DoLockRun(const std::string& name) override {
    State(name);
    if (foreign_locks.count(name) != 0) {
      Fail(TrialStoreError::Kind::kLocked, "run '" + name +
                                               "' is being written by pid 4242 on host "
                                               "fake-host; wait for it or stop that process");
    }
    if (!locks_->insert(name).second) {
      Fail(TrialStoreError::Kind::kLocked,
           "run '" + name + "' is being written by this process already");
    }
    return std::make_unique<Lock>(locks_, name);
  }

  bool DoIsRunLocked(const std::string& name) override {
    return locks_->count(name) != 0 || foreign_locks.count(name) != 0;
  }

  void DoSetRunStatus(const std::string& name, RunStatus status, double wall_seconds,
                      const std::string& message) override {
    BeginWrite();
    RunRecord& record = State(name).record;
    record.status = status;
    record.wall_seconds = wall_seconds;
    record.status_message = message;
    record.updated_utc = (time_source_ != nullptr ? *time_source_ : clock).UtcTimestamp();
    ++committed_writes_;
  }

  void DoAddTrial(const std::string& run, const TrialRecord& trial) override {
    BeginWrite();
    RunState& state = State(run);
    if (state.trials.count(trial.number) != 0) {
      Fail(TrialStoreError::Kind::kExists, "run '" + run + "' has a trial " +
                                               std::to_string(trial.number) +
                                               " already; load the history and continue after it");
    }
    state.trials.emplace(trial.number, trial);
    ++committed_writes_;
  }

  void DoCompleteTrial(const std::string& run, int number, int successes,
                       double cost) override {
    BeginWrite();
    RunState& state = State(run);
    const auto it = state.trials.find(number);
    if (it == state.trials.end()) {
      Fail(TrialStoreError::Kind::kNotFound,
           "run '" + run + "' has no trial " + std::to_string(number) + " to complete");
    }
    TrialRecord& trial = it->second;
    CheckTrialCompletable(run, number, successes, trial.status, trial.episodes);
    trial.status = TrialStatus::kComplete;
    trial.successes = successes;
    trial.cost = cost;
    ++committed_writes_;
  }

  void DoAddEvaluation(const std::string& run, const EvaluationRecord& evaluation) override {
    const std::string what = "run '" + run + "' evaluation " + std::to_string(evaluation.number);
    BeginWrite();
    RunState& state = State(run);
    if (state.evaluations.count(evaluation.number) != 0) {
      Fail(TrialStoreError::Kind::kExists,
           what + " exists already; load the history and continue after it");
    }
    state.evaluations.emplace(evaluation.number, evaluation);
    ++committed_writes_;
  }

  void DoCompleteEvaluation(const std::string& run, int number, int successes) override {
    const std::string what = "run '" + run + "' evaluation " + std::to_string(number);
    BeginWrite();
    RunState& state = State(run);
    const auto it = state.evaluations.find(number);
    if (it == state.evaluations.end()) {
      Fail(TrialStoreError::Kind::kNotFound, what + " is not stored");
    }
    EvaluationRecord& evaluation = it->second;
    CheckEvaluationCompletable(run, number, successes, evaluation.status, evaluation.episodes);
    evaluation.status = EvaluationStatus::kComplete;
    evaluation.successes = successes;
    ++committed_writes_;
  }

  // Inside a write: the run's state after checking that the episode's owner
  // is stored and has room for its index.
  RunState& CheckOwner(const std::string& run, const EpisodeRecord& episode,
                       const std::string& what) {
    RunState& state = State(run);
    int planned = 0;
    if (episode.set == EpisodeSet::kTraining) {
      const auto it = state.trials.find(episode.owner);
      if (it == state.trials.end()) {
        Fail(TrialStoreError::Kind::kNotFound, what + ": the trial is not stored; add it first");
      }
      planned = it->second.episodes;
    } else {
      const auto it = state.evaluations.find(episode.owner);
      if (it == state.evaluations.end()) {
        Fail(TrialStoreError::Kind::kNotFound,
             what + ": the evaluation is not stored; add it first");
      }
      planned = it->second.episodes;
    }
    CheckEpisodeFitsOwner(run, episode, planned);
    return state;
  }

  static std::string EpisodeName(const std::string& run, const EpisodeRecord& episode) {
    return "run '" + run + "' " +
           (episode.set == EpisodeSet::kTraining ? "trial " : "evaluation ") +
           std::to_string(episode.owner) + " episode " + std::to_string(episode.index);
  }

  void DoAddEpisode(const std::string& run, const EpisodeRecord& episode) override {
    const std::string what = EpisodeName(run, episode);
    BeginWrite();
    RunState& state = CheckOwner(run, episode, what);
    const EpisodeKey key{static_cast<int>(episode.set), episode.owner, episode.index};
    if (state.episodes.count(key) != 0) {
      Fail(TrialStoreError::Kind::kExists, what + " is stored already; it must not be repeated");
    }
    state.episodes.emplace(key, episode);
    ++committed_writes_;
  }

  void DoAddAbortedEpisode(const std::string& run, const EpisodeRecord& episode) override {
    BeginWrite();
    RunState& state = CheckOwner(run, episode, EpisodeName(run, episode));
    const EpisodeKey key{static_cast<int>(episode.set), episode.owner, episode.index};
    CheckAbortedEpisodeNotStored(run, episode, state.episodes.count(key) != 0);
    state.aborted.push_back(episode);
    ++committed_writes_;
  }

  RunHistory DoLoadHistory(const std::string& run) override {
    const RunState& state = State(run);
    RunHistory history{state.record, {}, {}, {}, state.aborted};
    for (const auto& entry : state.trials) history.trials.push_back(entry.second);
    for (const auto& entry : state.evaluations) history.evaluations.push_back(entry.second);
    // std::map orders by (set, owner, index), the port's order.
    for (const auto& entry : state.episodes) history.episodes.push_back(entry.second);
    return history;
  }

  std::string DoDescribe() const override { return name_; }

  std::string name_;
  std::vector<RunState> runs_;  // in creation order
  std::shared_ptr<std::set<std::string>> locks_;
  const Clock* time_source_ = nullptr;
  int mutating_calls_ = 0;
  int committed_writes_ = 0;
};

}  // namespace boptgmm::testing
