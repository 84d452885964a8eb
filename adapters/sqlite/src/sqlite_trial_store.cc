#include "boptgmm/adapters/sqlite/sqlite_trial_store.h"

#include <sqlite3.h>
#include <unistd.h>

#include <array>
#include <climits>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "connection.h"
#include "open_database.h"
#include "records.h"
#include "row_reader.h"
#include "run_lock_file.h"
#include "store_connection.h"

namespace boptgmm {
namespace {

namespace fs = std::filesystem;
using Kind = TrialStoreError::Kind;
using sqlite::Connection;
using sqlite::RowReader;
using sqlite::Statement;

std::string HostName() {
  std::array<char, 256> name{};
  if (::gethostname(name.data(), name.size() - 1) != 0) return "unknown host";
  return name.data();
}

std::string RunLabel(const std::string& name) { return "run '" + name + "'"; }

std::string OwnerLabel(EpisodeSet set, int owner) {
  return std::string(set == EpisodeSet::kTraining ? "trial " : "evaluation ") +
         std::to_string(owner);
}

// What the store and its lock handles share, so a handle that outlives the
// store still releases cleanly.
struct Shared {
  Shared(std::unique_ptr<Connection> connection, bool read_only)
      : db(std::move(connection)),
        locks(LockFilePath(db->path()), /*may_create=*/!read_only) {}
  // Beside the database as the file system resolves it, so that every
  // spelling of its path (symlinks, "..", relative) shares one lock file.
  static fs::path LockFilePath(const fs::path& database) {
    std::error_code error;
    const fs::path resolved = fs::weakly_canonical(database, error);
    return fs::path((error ? database : resolved).string() + ".locks");
  }
  std::unique_ptr<Connection> db;
  sqlite::RunLockFile locks;
  // Runs this store holds: its own OFD locks never conflict with themselves.
  std::set<std::int64_t> held;
};

class SqliteRunLock final : public RunLock {
 public:
  SqliteRunLock(std::shared_ptr<Shared> shared, std::int64_t run_id)
      : shared_(std::move(shared)), run_id_(run_id) {}
  ~SqliteRunLock() override {
    // The holder row is only a description for kLocked messages; a stale one
    // is harmless, so a failure to delete it is ignored.
    try {
      Connection& db = *shared_->db;
      db.Write("releasing a run lock", [&] {
        Statement(db, "DELETE FROM run_holders WHERE run = ? AND pid = ? AND host = ?")
            .Bind(1, run_id_)
            .Bind(2, static_cast<std::int64_t>(::getpid()))
            .Bind(3, HostName())
            .Run("releasing a run lock");
      });
    } catch (...) {
    }
    shared_->locks.Unlock(run_id_);
    shared_->held.erase(run_id_);
  }

 private:
  std::shared_ptr<Shared> shared_;
  std::int64_t run_id_;
};

// The port over one connection. Argument and stored-state checks are the
// port's (TrialStore's public methods and Check* functions); this class only
// reads and writes rows, each mutating call in one BEGIN IMMEDIATE transaction.
class SqliteTrialStore final : public TrialStore {
 public:
  SqliteTrialStore(std::unique_ptr<Connection> db, bool read_only, const Clock* clock)
      : shared_(std::make_shared<Shared>(std::move(db), read_only)),
        read_only_(read_only),
        clock_(clock) {}

 private:
  Connection& db() { return *shared_->db; }
  const fs::path& path() const { return shared_->db->path(); }

  [[noreturn]] void Fail(Kind kind, const std::string& detail) const {
    sqlite::ThrowStoreError(kind, path(), detail);
  }

  void RequireWritable(const std::string& action) const {
    if (read_only_) {
      throw TrialStoreError(Kind::kReadOnly, path().string() + ": opened read-only, cannot " +
                                                 action + "; open the store read-write to do so");
    }
  }

  std::optional<std::int64_t> FindRunId(const std::string& name) {
    Statement find(db(), "SELECT id FROM runs WHERE name = ?");
    find.Bind(1, name);
    if (!find.Step("looking up " + RunLabel(name))) return std::nullopt;
    return find.Int(0);
  }

  std::int64_t RunId(const std::string& name) {
    const std::optional<std::int64_t> id = FindRunId(name);
    if (!id) Fail(Kind::kNotFound, "no " + RunLabel(name));
    return *id;
  }

  // Whether the row `sql` selects (with ? = run id, number) exists.
  bool RowExists(const char* sql, std::int64_t id, int number, const std::string& context) {
    Statement exists(db(), sql);
    exists.Bind(1, id).Bind(2, number);
    return exists.Step(context);
  }

  void DoCreateRun(const RunDefinition& run) override {
    RequireWritable("create " + RunLabel(run.name));
    const std::string context = "creating " + RunLabel(run.name);
    db().Write(context, [&] {
      if (FindRunId(run.name)) {
        Fail(Kind::kExists, RunLabel(run.name) + " exists already; choose another name or resume it");
      }
      sqlite::InsertRun(db(), run, context);
    });
  }

  std::optional<RunRecord> DoFindRun(const std::string& name) override {
    return db().Read("reading " + RunLabel(name), [&]() -> std::optional<RunRecord> {
      Statement find(db(), (std::string(sqlite::kSelectRuns) + "WHERE name = ?").c_str());
      find.Bind(1, name);
      if (!find.Step("reading " + RunLabel(name))) return std::nullopt;
      return sqlite::ReadRun(db(), find);
    });
  }

  std::vector<RunRecord> DoListRuns() override {
    return db().Read("listing the runs", [&] {
      std::vector<RunRecord> runs;
      Statement list(db(), (std::string(sqlite::kSelectRuns) + "ORDER BY id").c_str());
      while (list.Step("listing the runs")) runs.push_back(sqlite::ReadRun(db(), list));
      return runs;
    });
  }

  std::unique_ptr<RunLock> DoLockRun(const std::string& name) override {
    RequireWritable("lock " + RunLabel(name));
    const std::int64_t id = RunId(name);
    if (shared_->held.count(id) != 0) {
      Fail(Kind::kLocked, RunLabel(name) + " is being written by this process (pid " +
                              std::to_string(::getpid()) + ") already");
    }
    if (!shared_->locks.TryLock(id)) {
      Fail(Kind::kLocked, RunLabel(name) + " is being written by " + DescribeHolder(id));
    }
    const std::string context = "recording the holder of " + RunLabel(name);
    try {
      db().Write(context, [&] {
        Statement(db(),
                  "INSERT OR REPLACE INTO run_holders (run, pid, host, since_utc) "
                  "VALUES (?, ?, ?, ?)")
            .Bind(1, id)
            .Bind(2, static_cast<std::int64_t>(::getpid()))
            .Bind(3, HostName())
            .Bind(4, clock_->UtcTimestamp())
            .Run(context);
      });
    } catch (...) {
      shared_->locks.Unlock(id);
      throw;
    }
    shared_->held.insert(id);
    return std::make_unique<SqliteRunLock>(shared_, id);
  }

  std::string DescribeHolder(std::int64_t id) {
    Statement holder(db(), "SELECT pid, host, since_utc FROM run_holders WHERE run = ?");
    holder.Bind(1, id);
    if (!holder.Step("reading the holder of a run lock")) return "another process";
    return "pid " + std::to_string(holder.Int(0)) + " on host " + holder.Text(1) + " since " +
           holder.Text(2);
  }

  bool DoIsRunLocked(const std::string& name) override {
    const std::optional<std::int64_t> id = FindRunId(name);
    if (!id) return false;
    if (shared_->held.count(*id) != 0) return true;
    return shared_->locks.IsLockedElsewhere(*id);
  }

  void DoSetRunStatus(const std::string& name, RunStatus status, double wall_seconds,
                      const std::string& message) override {
    RequireWritable("set the status of " + RunLabel(name));
    const std::string context = "setting the status of " + RunLabel(name);
    db().Write(context, [&] {
      const std::int64_t id = RunId(name);
      Statement(db(),
                "UPDATE runs SET status = ?, wall_seconds = ?, status_message = ?, "
                "updated_utc = ? WHERE id = ?")
          .Bind(1, std::string(ToString(status)))
          .BindDouble(2, wall_seconds)
          .Bind(3, message)
          .Bind(4, clock_->UtcTimestamp())
          .Bind(5, id)
          .Run(context);
    });
  }

  void DoAddTrial(const std::string& run, const TrialRecord& trial) override {
    const std::string what = RunLabel(run) + " trial " + std::to_string(trial.number);
    RequireWritable("store " + what);
    const std::string context = "storing " + what;
    db().Write(context, [&] {
      const std::int64_t id = RunId(run);
      if (RowExists("SELECT 1 FROM trials WHERE run = ? AND number = ?", id, trial.number,
                    context)) {
        Fail(Kind::kExists, what + " is stored already; load the history and continue after it");
      }
      sqlite::InsertTrial(db(), id, trial, context);
    });
  }

  void DoCompleteTrial(const std::string& run, int number, int successes,
                       double cost) override {
    const std::string what = RunLabel(run) + " trial " + std::to_string(number);
    RequireWritable("complete " + what);
    const std::string context = "completing " + what;
    db().Write(context, [&] {
      const std::int64_t id = RunId(run);
      Statement find(db(), "SELECT status, episodes FROM trials WHERE run = ? AND number = ?");
      find.Bind(1, id).Bind(2, number);
      if (!find.Step(context)) Fail(Kind::kNotFound, what + " is not stored");
      const RowReader read(find, path(), "table trials, " + what);
      CheckTrialCompletable(run, number, successes,
                            read.Status<TrialStatus>(0, "status", TrialStatusFromString),
                            read.Int32(1, "episodes"));
      Statement(db(),
                "UPDATE trials SET status = ?, successes = ?, cost = ? WHERE run = ? AND "
                "number = ?")
          .Bind(1, std::string(ToString(TrialStatus::kComplete)))
          .Bind(2, successes)
          .BindDouble(3, cost)
          .Bind(4, id)
          .Bind(5, number)
          .Run(context);
    });
  }

  void DoAddEvaluation(const std::string& run, const EvaluationRecord& evaluation) override {
    const std::string what = RunLabel(run) + " evaluation " + std::to_string(evaluation.number);
    RequireWritable("store " + what);
    const std::string context = "storing " + what;
    db().Write(context, [&] {
      const std::int64_t id = RunId(run);
      if (RowExists("SELECT 1 FROM evaluations WHERE run = ? AND number = ?", id,
                    evaluation.number, context)) {
        Fail(Kind::kExists, what + " is stored already; load the history and continue after it");
      }
      sqlite::InsertEvaluation(db(), id, evaluation, context);
    });
  }

  void DoCompleteEvaluation(const std::string& run, int number, int successes) override {
    const std::string what = RunLabel(run) + " evaluation " + std::to_string(number);
    RequireWritable("complete " + what);
    const std::string context = "completing " + what;
    db().Write(context, [&] {
      const std::int64_t id = RunId(run);
      Statement find(db(),
                     "SELECT status, episodes FROM evaluations WHERE run = ? AND number = ?");
      find.Bind(1, id).Bind(2, number);
      if (!find.Step(context)) Fail(Kind::kNotFound, what + " is not stored");
      const RowReader read(find, path(), "table evaluations, " + what);
      CheckEvaluationCompletable(
          run, number, successes,
          read.Status<EvaluationStatus>(0, "status", EvaluationStatusFromString),
          read.Int32(1, "episodes"));
      Statement(db(),
                "UPDATE evaluations SET status = ?, successes = ? WHERE run = ? AND number = ?")
          .Bind(1, std::string(ToString(EvaluationStatus::kComplete)))
          .Bind(2, successes)
          .Bind(3, id)
          .Bind(4, number)
          .Run(context);
    });
  }

  // Inside a write: the run's id, after checking that the episode's owner
  // is stored and has room for its index; *stored tells whether the
  // episode itself is stored already.
  std::int64_t CheckEpisodeOwner(const std::string& run, const EpisodeRecord& episode,
                                 const std::string& what, const std::string& context,
                                 bool* stored) {
    const std::int64_t id = RunId(run);
    Statement owner(db(), episode.set == EpisodeSet::kTraining
                              ? "SELECT episodes FROM trials WHERE run = ? AND number = ?"
                              : "SELECT episodes FROM evaluations WHERE run = ? AND number = ?");
    owner.Bind(1, id).Bind(2, episode.owner);
    if (!owner.Step(context)) {
      Fail(Kind::kNotFound, what + ": its " + OwnerLabel(episode.set, episode.owner) +
                                " is not stored; store it first");
    }
    CheckEpisodeFitsOwner(
        run, episode,
        RowReader(owner, path(), "table trials/evaluations, " + what).Int32(0, "episodes"));
    Statement exists(db(),
                     "SELECT 1 FROM episodes WHERE run = ? AND episode_set = ? AND owner = ? "
                     "AND idx = ?");
    exists.Bind(1, id)
        .Bind(2, std::string(ToString(episode.set)))
        .Bind(3, episode.owner)
        .Bind(4, episode.index);
    *stored = exists.Step(context);
    return id;
  }

  void DoAddEpisode(const std::string& run, const EpisodeRecord& episode) override {
    const std::string what = RunLabel(run) + " " + OwnerLabel(episode.set, episode.owner) +
                             " episode " + std::to_string(episode.index);
    RequireWritable("store " + what);
    const std::string context = "storing " + what;
    db().Write(context, [&] {
      bool stored = false;
      const std::int64_t id = CheckEpisodeOwner(run, episode, what, context, &stored);
      if (stored) Fail(Kind::kExists, what + " is stored already; an episode must not be repeated");
      sqlite::InsertEpisode(db(), id, episode, context);
    });
  }

  void DoAddAbortedEpisode(const std::string& run, const EpisodeRecord& episode) override {
    const std::string what = RunLabel(run) + " " + OwnerLabel(episode.set, episode.owner) +
                             " episode " + std::to_string(episode.index) + " (aborted attempt)";
    RequireWritable("store " + what);
    const std::string context = "storing " + what;
    db().Write(context, [&] {
      bool stored = false;
      const std::int64_t id = CheckEpisodeOwner(run, episode, what, context, &stored);
      CheckAbortedEpisodeNotStored(run, episode, stored);
      sqlite::InsertAbortedEpisode(db(), id, episode, context);
    });
  }

  RunHistory DoLoadHistory(const std::string& run) override {
    const std::string context = "loading the history of " + RunLabel(run);
    return db().Read(context, [&] {
      Statement find(db(), (std::string(sqlite::kSelectRuns) + "WHERE name = ?").c_str());
      find.Bind(1, run);
      if (!find.Step(context)) Fail(Kind::kNotFound, "no " + RunLabel(run));
      const std::int64_t id = find.Int(0);
      return RunHistory{.run = sqlite::ReadRun(db(), find),
                        .trials = sqlite::ReadTrials(db(), id, run, context),
                        .evaluations = sqlite::ReadEvaluations(db(), id, run, context),
                        .episodes = sqlite::ReadEpisodes(db(), id, run, context),
                        .aborted = sqlite::ReadAbortedEpisodes(db(), id, run, context)};
    });
  }

  std::string DoDescribe() const override { return path().string(); }

  friend Connection& sqlite::StoreConnection(TrialStoreReader& store);

  std::shared_ptr<Shared> shared_;
  bool read_only_;
  const Clock* clock_;  // null for a read-only store, which never stamps a time
};

}  // namespace

sqlite::Connection& sqlite::StoreConnection(TrialStoreReader& store) {
  return dynamic_cast<SqliteTrialStore&>(store).db();
}

std::unique_ptr<TrialStore> OpenSqliteTrialStore(const SqliteTrialStoreOptions& options) {
  if (options.path.empty()) throw InvalidArgument("OpenSqliteTrialStore: the path is empty");
  if (options.busy_timeout.count() < 0 || options.busy_timeout.count() > INT_MAX) {
    throw InvalidArgument("OpenSqliteTrialStore: busy_timeout " +
                          std::to_string(options.busy_timeout.count()) +
                          " ms must lie in [0, INT_MAX]");
  }
  const bool read_only = options.access == SqliteTrialStoreOptions::Access::kReadOnly;
  if (!read_only && options.clock == nullptr) {
    throw InvalidArgument("OpenSqliteTrialStore: " + options.path.string() +
                          ": a read-write store needs a clock (options.clock)");
  }
  return std::make_unique<SqliteTrialStore>(sqlite::OpenDatabase(options), read_only,
                                            options.clock);
}

std::unique_ptr<TrialStoreReader> OpenSqliteTrialStoreReader(
    const std::filesystem::path& path, std::chrono::milliseconds busy_timeout) {
  return OpenSqliteTrialStore({.path = path,
                               .access = SqliteTrialStoreOptions::Access::kReadOnly,
                               .busy_timeout = busy_timeout});
}

}  // namespace boptgmm
