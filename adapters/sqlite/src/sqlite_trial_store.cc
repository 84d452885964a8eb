#include "boptgmm/adapters/sqlite/sqlite_trial_store.h"

#include <sqlite3.h>
#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <climits>
#include <cstdio>
#include <cstring>
#include <cmath>
#include <ctime>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

#include "codec.h"
#include "connection.h"
#include "run_lock_file.h"
#include "schema.h"

namespace boptgmm {
namespace {

namespace fs = std::filesystem;
using Kind = TrialStoreError::Kind;
using sqlite::Connection;
using sqlite::Statement;

std::string NowUtc() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  std::array<char, 32> text{};
  std::strftime(text.data(), text.size(), "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text.data();
}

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

// Reads the columns of one row, turning anything that does not decode into
// kCorrupt naming the table, the row and the column.
class RowReader {
 public:
  RowReader(const Statement& statement, const fs::path& path, std::string row)
      : statement_(statement), path_(path), row_(std::move(row)) {}

  [[noreturn]] void Corrupt(const std::string& detail) const {
    sqlite::ThrowStoreError(Kind::kCorrupt, path_, row_ + ": " + detail);
  }

  std::int64_t Int(int column, const char* name) const {
    if (statement_.ColumnType(column) != SQLITE_INTEGER) Corrupt(std::string(name) + " is not an integer");
    return statement_.Int(column);
  }
  int Int32(int column, const char* name) const {
    const std::int64_t value = Int(column, name);
    if (value < INT_MIN || value > INT_MAX) {
      Corrupt(std::string(name) + " = " + std::to_string(value) + " is out of range");
    }
    return static_cast<int>(value);
  }
  std::string Text(int column, const char* name) const {
    if (statement_.ColumnType(column) != SQLITE_TEXT) Corrupt(std::string(name) + " is not text");
    return statement_.Text(column);
  }
  // NULL reads as NaN, the one value SQLite cannot store as REAL.
  double ExactDouble(int column, const char* name) const {
    switch (statement_.ColumnType(column)) {
      case SQLITE_NULL:
        return std::numeric_limits<double>::quiet_NaN();
      case SQLITE_FLOAT:
        return statement_.Double(column);
      case SQLITE_INTEGER:
        return static_cast<double>(statement_.Int(column));
      default:
        Corrupt(std::string(name) + " is not a number");
    }
  }
  std::pair<const unsigned char*, std::size_t> Blob(int column, const char* name,
                                                    bool nullable = false) const {
    const int type = statement_.ColumnType(column);
    if (!(type == SQLITE_BLOB || (nullable && type == SQLITE_NULL))) {
      Corrupt(std::string(name) + " is not a blob");
    }
    return statement_.Blob(column);
  }
  Eigen::VectorXd Vector(int column, const char* name) const {
    const auto [data, size] = Blob(column, name);
    std::optional<Eigen::VectorXd> v = sqlite::DecodeVector(data, size);
    if (!v) Corrupt(std::string(name) + " has " + std::to_string(size) + " bytes, not a multiple of 8");
    return *v;
  }
  std::uint64_t Seed(int column) const {
    const std::string text = Text(column, "seed");
    const std::optional<std::uint64_t> seed = sqlite::SeedFromText(text);
    if (!seed) Corrupt("seed '" + text + "' is not a decimal number in [0, 2^64)");
    return *seed;
  }
  template <typename Enum, typename Parse>
  Enum Status(int column, Parse parse) const {
    const std::string text = Text(column, "status");
    try {
      return parse(text);
    } catch (const InvalidArgument& e) {
      Corrupt(e.what());
    }
  }

 private:
  const Statement& statement_;
  const fs::path& path_;
  std::string row_;
};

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

class SqliteTrialStore final : public TrialStore {
 public:
  SqliteTrialStore(std::unique_ptr<Connection> db, bool read_only)
      : shared_(std::make_shared<Shared>(std::move(db), read_only)), read_only_(read_only) {}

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

  static constexpr const char* kRunColumns =
      "SELECT id, name, seed, kind, software_version, created_utc, updated_utc, status, "
      "status_message, wall_seconds, policy_components, policy_state_dim, policy FROM runs ";

  RunRecord ReadRun(const Statement& row) {
    const std::int64_t id = row.Int(0);
    const std::string name = row.Text(1);
    const RowReader read(row, path(), "table runs, " + RunLabel(name));
    RunDefinition definition{.name = name,
                             .seed = read.Seed(2),
                             .kind = read.Text(3, "kind"),
                             .configuration = {},
                             .base_policy = std::nullopt,
                             .software_version = read.Text(4, "software_version"),
                             .created_utc = read.Text(5, "created_utc")};
    const auto [policy, policy_size] = read.Blob(12, "policy");
    try {
      definition.base_policy = sqlite::DecodePolicy(policy, policy_size,
                                                    read.Int(10, "policy_components"),
                                                    read.Int(11, "policy_state_dim"));
    } catch (const InvalidArgument& e) {
      read.Corrupt(std::string("the base policy does not decode: ") + e.what());
    }
    Statement config(db(), "SELECT key, value FROM run_config WHERE run = ? ORDER BY position");
    config.Bind(1, id);
    while (config.Step("reading the configuration of " + RunLabel(name))) {
      const RowReader entry(config, path(), "table run_config, " + RunLabel(name));
      definition.configuration.emplace_back(entry.Text(0, "key"), entry.Text(1, "value"));
    }
    return RunRecord{.definition = std::move(definition),
                     .status = read.Status<RunStatus>(7, RunStatusFromString),
                     .wall_seconds = read.ExactDouble(9, "wall_seconds"),
                     .status_message = read.Text(8, "status_message"),
                     .updated_utc = read.Text(6, "updated_utc")};
  }

  void DoCreateRun(const RunDefinition& run) override {
    // TrialStore::CreateRun checked the name, the configuration and the policy.
    std::set<std::string> keys;
    for (const auto& entry : run.configuration) {
      if (!keys.insert(entry.first).second) {
        throw InvalidArgument(RunLabel(run.name) + " configuration repeats key '" + entry.first +
                              "'");
      }
    }
    RequireWritable("create " + RunLabel(run.name));
    const Gmm& policy = *run.base_policy;
    const std::string context = "creating " + RunLabel(run.name);
    db().Write(context, [&] {
      if (FindRunId(run.name)) {
        Fail(Kind::kExists, RunLabel(run.name) + " exists already; choose another name or resume it");
      }
      Statement insert(db(),
                       "INSERT INTO runs (name, seed, kind, software_version, created_utc, "
                       "updated_utc, status, status_message, wall_seconds, policy_components, "
                       "policy_state_dim, policy) VALUES (?, ?, ?, ?, ?, ?, ?, '', 0.0, ?, ?, ?)");
      insert.Bind(1, run.name)
          .Bind(2, sqlite::SeedToText(run.seed))
          .Bind(3, run.kind)
          .Bind(4, run.software_version)
          .Bind(5, run.created_utc)
          .Bind(6, run.created_utc)
          .Bind(7, std::string(ToString(RunStatus::kRunning)))
          .Bind(8, policy.num_components())
          .Bind(9, policy.state_dim())
          .Bind(10, sqlite::EncodePolicy(policy))
          .Run(context);
      const std::int64_t id = sqlite3_last_insert_rowid(db().handle());
      Statement entry(db(), "INSERT INTO run_config (run, position, key, value) VALUES (?, ?, ?, ?)");
      for (std::size_t i = 0; i < run.configuration.size(); ++i) {
        entry.Bind(1, id)
            .Bind(2, static_cast<std::int64_t>(i))
            .Bind(3, run.configuration[i].first)
            .Bind(4, run.configuration[i].second)
            .Run(context);
      }
    });
  }

  std::optional<RunRecord> DoFindRun(const std::string& name) override {
    return db().Read("reading " + RunLabel(name), [&]() -> std::optional<RunRecord> {
      Statement find(db(), (std::string(kRunColumns) + "WHERE name = ?").c_str());
      find.Bind(1, name);
      if (!find.Step("reading " + RunLabel(name))) return std::nullopt;
      return ReadRun(find);
    });
  }

  std::vector<RunRecord> DoListRuns() override {
    return db().Read("listing the runs", [&] {
      std::vector<RunRecord> runs;
      Statement list(db(), (std::string(kRunColumns) + "ORDER BY id").c_str());
      while (list.Step("listing the runs")) runs.push_back(ReadRun(list));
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
            .Bind(4, NowUtc())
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
    if (!std::isfinite(wall_seconds) || wall_seconds < 0.0) {
      throw InvalidArgument(RunLabel(name) + ": wall_seconds " + std::to_string(wall_seconds) +
                            " must be finite and >= 0");
    }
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
          .Bind(4, NowUtc())
          .Bind(5, id)
          .Run(context);
    });
  }

  static void CheckCounts(const std::string& what, int episodes, int successes) {
    if (episodes < 0 || successes < 0 || successes > episodes) {
      throw InvalidArgument(what + ": successes " + std::to_string(successes) +
                            " must lie in [0, episodes " + std::to_string(episodes) + "]");
    }
  }

  void DoAddTrial(const std::string& run, const TrialRecord& trial) override {
    const std::string what = RunLabel(run) + " trial " + std::to_string(trial.number);
    if (trial.number < 0) throw InvalidArgument(what + ": the number is negative");
    CheckCounts(what, trial.episodes, trial.successes);
    RequireWritable("store " + what);
    db().Write("storing " + what, [&] {
      const std::int64_t id = RunId(run);
      Statement exists(db(), "SELECT 1 FROM trials WHERE run = ? AND number = ?");
      exists.Bind(1, id).Bind(2, trial.number);
      if (exists.Step("storing " + what)) {
        Fail(Kind::kExists, what + " is stored already; load the history and continue after it");
      }
      Statement(db(),
                "INSERT INTO trials (run, number, update_vector, status, episodes, successes, "
                "cost, message) VALUES (?, ?, ?, ?, ?, ?, ?, ?)")
          .Bind(1, id)
          .Bind(2, trial.number)
          .Bind(3, sqlite::EncodeVector(trial.update))
          .Bind(4, std::string(ToString(trial.status)))
          .Bind(5, trial.episodes)
          .Bind(6, trial.successes)
          .BindDouble(7, trial.cost)
          .Bind(8, trial.message)
          .Run("storing " + what);
    });
  }

  void DoCompleteTrial(const std::string& run, int number, int successes,
                       double cost) override {
    // TrialStore::CompleteTrial checked that successes >= 0 and the cost is finite.
    const std::string what = RunLabel(run) + " trial " + std::to_string(number);
    RequireWritable("complete " + what);
    db().Write("completing " + what, [&] {
      const std::int64_t id = RunId(run);
      Statement find(db(), "SELECT status, episodes FROM trials WHERE run = ? AND number = ?");
      find.Bind(1, id).Bind(2, number);
      if (!find.Step("completing " + what)) Fail(Kind::kNotFound, what + " is not stored");
      const RowReader read(find, path(), "table trials, " + what);
      const auto status = read.Status<TrialStatus>(0, TrialStatusFromString);
      CheckCounts(what, read.Int32(1, "episodes"), successes);
      if (status != TrialStatus::kPending) {
        throw InvalidArgument(what + " is " + std::string(ToString(status)) + ", not pending");
      }
      Statement(db(),
                "UPDATE trials SET status = ?, successes = ?, cost = ? WHERE run = ? AND "
                "number = ?")
          .Bind(1, std::string(ToString(TrialStatus::kComplete)))
          .Bind(2, successes)
          .BindDouble(3, cost)
          .Bind(4, id)
          .Bind(5, number)
          .Run("completing " + what);
    });
  }

  void DoAddEvaluation(const std::string& run, const EvaluationRecord& evaluation) override {
    const std::string what = RunLabel(run) + " evaluation " + std::to_string(evaluation.number);
    if (evaluation.number < 0 || evaluation.trial < -1 || evaluation.training_episodes < 0) {
      throw InvalidArgument(what + ": number, trial (" + std::to_string(evaluation.trial) +
                            ") or training_episodes (" +
                            std::to_string(evaluation.training_episodes) + ") out of range");
    }
    CheckCounts(what, evaluation.episodes, evaluation.successes);
    RequireWritable("store " + what);
    db().Write("storing " + what, [&] {
      const std::int64_t id = RunId(run);
      Statement exists(db(), "SELECT 1 FROM evaluations WHERE run = ? AND number = ?");
      exists.Bind(1, id).Bind(2, evaluation.number);
      if (exists.Step("storing " + what)) {
        Fail(Kind::kExists, what + " is stored already; load the history and continue after it");
      }
      Statement(db(),
                "INSERT INTO evaluations (run, number, trial, update_vector, training_episodes, "
                "episodes, successes, status) VALUES (?, ?, ?, ?, ?, ?, ?, ?)")
          .Bind(1, id)
          .Bind(2, evaluation.number)
          .Bind(3, evaluation.trial)
          .Bind(4, sqlite::EncodeVector(evaluation.update))
          .Bind(5, evaluation.training_episodes)
          .Bind(6, evaluation.episodes)
          .Bind(7, evaluation.successes)
          .Bind(8, std::string(ToString(evaluation.status)))
          .Run("storing " + what);
    });
  }

  void DoCompleteEvaluation(const std::string& run, int number, int successes) override {
    const std::string what = RunLabel(run) + " evaluation " + std::to_string(number);
    if (successes < 0) {
      throw InvalidArgument(what + ": successes " + std::to_string(successes) + " is negative");
    }
    RequireWritable("complete " + what);
    db().Write("completing " + what, [&] {
      const std::int64_t id = RunId(run);
      Statement find(db(),
                     "SELECT status, episodes FROM evaluations WHERE run = ? AND number = ?");
      find.Bind(1, id).Bind(2, number);
      if (!find.Step("completing " + what)) Fail(Kind::kNotFound, what + " is not stored");
      const RowReader read(find, path(), "table evaluations, " + what);
      const auto status = read.Status<EvaluationStatus>(0, EvaluationStatusFromString);
      CheckCounts(what, read.Int32(1, "episodes"), successes);
      if (status != EvaluationStatus::kPending) throw InvalidArgument(what + " is complete already");
      Statement(db(),
                "UPDATE evaluations SET status = ?, successes = ? WHERE run = ? AND number = ?")
          .Bind(1, std::string(ToString(EvaluationStatus::kComplete)))
          .Bind(2, successes)
          .Bind(3, id)
          .Bind(4, number)
          .Run("completing " + what);
    });
  }

  void DoAddEpisode(const std::string& run, const EpisodeRecord& episode) override {
    const std::string what = RunLabel(run) + " " + OwnerLabel(episode.set, episode.owner) +
                             " episode " + std::to_string(episode.index);
    if (episode.index < 0 || episode.steps < 0) {
      throw InvalidArgument(what + ": index and steps (" + std::to_string(episode.steps) +
                            ") must be >= 0");
    }
    RequireWritable("store " + what);
    const std::string context = "storing " + what;
    db().Write(context, [&] {
      const std::int64_t id = RunId(run);
      Statement owner(db(), episode.set == EpisodeSet::kTraining
                                ? "SELECT episodes FROM trials WHERE run = ? AND number = ?"
                                : "SELECT episodes FROM evaluations WHERE run = ? AND number = ?");
      owner.Bind(1, id).Bind(2, episode.owner);
      if (!owner.Step(context)) {
        Fail(Kind::kNotFound, what + ": its " + OwnerLabel(episode.set, episode.owner) +
                                  " is not stored; store it first");
      }
      const int planned =
          RowReader(owner, path(), "table trials/evaluations, " + what).Int32(0, "episodes");
      if (episode.index >= planned) {
        throw InvalidArgument(what + ": index must be below the " + std::to_string(planned) +
                              " episodes planned");
      }
      const std::string set(ToString(episode.set));
      Statement exists(db(),
                       "SELECT 1 FROM episodes WHERE run = ? AND episode_set = ? AND owner = ? "
                       "AND idx = ?");
      exists.Bind(1, id).Bind(2, set).Bind(3, episode.owner).Bind(4, episode.index);
      if (exists.Step(context)) {
        Fail(Kind::kExists, what + " is stored already; an episode must not be repeated");
      }
      Statement insert(db(),
                       "INSERT INTO episodes (run, episode_set, owner, idx, seed, reason, steps, "
                       "final_progress, duration_seconds, message, positions_rows, "
                       "positions_cols, positions) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
      insert.Bind(1, id)
          .Bind(2, set)
          .Bind(3, episode.owner)
          .Bind(4, episode.index)
          .Bind(5, sqlite::SeedToText(episode.seed))
          .Bind(6, episode.reason)
          .Bind(7, episode.steps)
          .BindDouble(8, episode.final_progress)
          .BindDouble(9, episode.duration_seconds)
          .Bind(10, episode.message)
          .Bind(11, static_cast<std::int64_t>(episode.positions.rows()))
          .Bind(12, static_cast<std::int64_t>(episode.positions.cols()));
      if (episode.positions.size() == 0) {
        insert.BindNull(13);
      } else {
        insert.Bind(13, sqlite::EncodeMatrix(episode.positions));
      }
      insert.Run(context);
    });
  }

  RunHistory DoLoadHistory(const std::string& run) override {
    const std::string context = "loading the history of " + RunLabel(run);
    return db().Read(context, [&] {
      Statement find(db(), (std::string(kRunColumns) + "WHERE name = ?").c_str());
      find.Bind(1, run);
      if (!find.Step(context)) Fail(Kind::kNotFound, "no " + RunLabel(run));
      const std::int64_t id = find.Int(0);
      RunHistory history{.run = ReadRun(find), .trials = {}, .evaluations = {}, .episodes = {}};

      Statement trials(db(),
                       "SELECT number, update_vector, status, episodes, successes, cost, message "
                       "FROM trials WHERE run = ? ORDER BY number");
      trials.Bind(1, id);
      while (trials.Step(context)) {
        const RowReader read(trials, path(),
                             "table trials, " + RunLabel(run) + " trial " +
                                 std::to_string(trials.Int(0)));
        history.trials.push_back(
            TrialRecord{.number = read.Int32(0, "number"),
                        .update = read.Vector(1, "update_vector"),
                        .status = read.Status<TrialStatus>(2, TrialStatusFromString),
                        .episodes = read.Int32(3, "episodes"),
                        .successes = read.Int32(4, "successes"),
                        .cost = read.ExactDouble(5, "cost"),
                        .message = read.Text(6, "message")});
      }

      Statement evaluations(db(),
                            "SELECT number, trial, update_vector, training_episodes, episodes, "
                            "successes, status FROM evaluations WHERE run = ? ORDER BY number");
      evaluations.Bind(1, id);
      while (evaluations.Step(context)) {
        const RowReader read(evaluations, path(),
                             "table evaluations, " + RunLabel(run) + " evaluation " +
                                 std::to_string(evaluations.Int(0)));
        history.evaluations.push_back(EvaluationRecord{
            .number = read.Int32(0, "number"),
            .trial = read.Int32(1, "trial"),
            .update = read.Vector(2, "update_vector"),
            .training_episodes = read.Int32(3, "training_episodes"),
            .episodes = read.Int32(4, "episodes"),
            .successes = read.Int32(5, "successes"),
            .status = read.Status<EvaluationStatus>(6, EvaluationStatusFromString)});
      }

      // 'training' sorts after 'evaluation' as text; the port orders training first.
      Statement episodes(db(),
                         "SELECT episode_set, owner, idx, seed, reason, steps, final_progress, "
                         "duration_seconds, message, positions_rows, positions_cols, positions "
                         "FROM episodes WHERE run = ? ORDER BY CASE episode_set WHEN 'training' "
                         "THEN 0 ELSE 1 END, owner, idx");
      episodes.Bind(1, id);
      while (episodes.Step(context)) {
        const std::string set_text = episodes.Text(0);
        const RowReader read(episodes, path(),
                             "table episodes, " + RunLabel(run) + " " + set_text + " " +
                                 std::to_string(episodes.Int(1)) + " episode " +
                                 std::to_string(episodes.Int(2)));
        EpisodeSet set = EpisodeSet::kTraining;
        if (set_text == ToString(EpisodeSet::kEvaluation)) {
          set = EpisodeSet::kEvaluation;
        } else if (set_text != ToString(EpisodeSet::kTraining)) {
          read.Corrupt("episode_set '" + set_text + "' is neither training nor evaluation");
        }
        const std::int64_t rows = read.Int(9, "positions_rows");
        const std::int64_t cols = read.Int(10, "positions_cols");
        const auto [data, size] = read.Blob(11, "positions", /*nullable=*/true);
        std::optional<Eigen::MatrixXd> positions = sqlite::DecodeMatrix(data, size, rows, cols);
        if (!positions) {
          read.Corrupt("positions has " + std::to_string(size) + " bytes, not " +
                       std::to_string(rows) + " x " + std::to_string(cols) + " doubles");
        }
        history.episodes.push_back(
            EpisodeRecord{.set = set,
                          .owner = read.Int32(1, "owner"),
                          .index = read.Int32(2, "idx"),
                          .seed = read.Seed(3),
                          .reason = read.Text(4, "reason"),
                          .steps = read.Int32(5, "steps"),
                          .final_progress = read.ExactDouble(6, "final_progress"),
                          .duration_seconds = read.ExactDouble(7, "duration_seconds"),
                          .message = read.Text(8, "message"),
                          .positions = std::move(*positions)});
      }
      return history;
    });
  }

  std::string DoDescribe() const override { return path().string(); }

  std::shared_ptr<Shared> shared_;
  bool read_only_;
};

}  // namespace
}  // namespace boptgmm

namespace boptgmm {
namespace {

// The fields of the 100-byte SQLite header the open checks need, read
// without SQLite so that a file we refuse is never handed to it for writing.
struct FileHeader {
  bool empty = false;
  std::uint32_t user_version = 0;
  std::uint32_t application_id = 0;
};

std::uint32_t BigEndian32(const unsigned char* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}

FileHeader ReadHeader(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    sqlite::ThrowStoreError(Kind::kIo, path, "cannot read the file");
  }
  std::array<unsigned char, 100> header{};
  in.read(reinterpret_cast<char*>(header.data()), header.size());
  const std::streamsize got = in.gcount();
  if (got == 0) return FileHeader{.empty = true};
  static constexpr char kMagic[] = "SQLite format 3";  // with its NUL: 16 bytes
  if (got < 100 || std::memcmp(header.data(), kMagic, sizeof kMagic) != 0) {
    sqlite::ThrowStoreError(Kind::kCorrupt, path,
                            "is not a bopt-gmm database (not an SQLite file at all)");
  }
  return FileHeader{.empty = false,
                    .user_version = BigEndian32(&header[60]),
                    .application_id = BigEndian32(&header[68])};
}

std::string Hex(std::uint32_t value) {
  std::array<char, 16> text{};
  std::snprintf(text.data(), text.size(), "0x%08X", value);
  return text.data();
}

[[noreturn]] void ThrowNewerSchema(const fs::path& path, std::int64_t version) {
  sqlite::ThrowStoreError(Kind::kNewerSchema, path,
                          "written by a newer bopt-gmm (schema " + std::to_string(version) +
                              ", this build reads <= " +
                              std::to_string(sqlite::CurrentSchemaVersion()) + ")");
}

void CheckOwner(const fs::path& path, std::uint32_t application_id, std::int64_t version,
                std::int64_t objects) {
  const auto ours = static_cast<std::uint32_t>(sqlite::kApplicationId);
  if (application_id == ours) return;
  if (application_id == 0 && version == 0 && objects == 0) return;  // empty: ours to fill
  sqlite::ThrowStoreError(Kind::kCorrupt, path,
                          "is not a bopt-gmm database (SQLite application_id " +
                              Hex(application_id) + ", bopt-gmm uses " + Hex(ours) +
                              (objects > 0 && application_id == 0
                                   ? ", and it holds another program's tables)"
                                   : ")"));
}

// The path part of an SQLite URI: '%', '?' and '#' would end or escape it.
std::string UriPath(const fs::path& path) {
  std::string uri;
  for (const char c : fs::absolute(path).string()) {
    if (c == '%' || c == '?' || c == '#') {
      std::array<char, 4> escaped{};
      std::snprintf(escaped.data(), escaped.size(), "%%%02X", static_cast<unsigned char>(c));
      uri += escaped.data();
    } else {
      uri += c;
    }
  }
  return uri;
}

bool Writable(const fs::path& path, int mode) {
  return ::faccessat(AT_FDCWD, path.c_str(), mode, AT_EACCESS) == 0;
}

std::unique_ptr<Connection> OpenChecked(const SqliteTrialStoreOptions& options) {
  const fs::path& path = options.path;
  const bool read_only = options.access == SqliteTrialStoreOptions::Access::kReadOnly;
  const fs::path directory = path.has_parent_path() ? path.parent_path() : fs::path(".");

  // 1. Outside SQLite: existence, permissions, and the header.
  std::error_code error;
  const fs::file_status status = fs::status(path, error);
  const bool exists = fs::exists(status);
  if (exists && !fs::is_regular_file(status)) {
    sqlite::ThrowStoreError(Kind::kIo, path, "is not a regular file");
  }
  if (!exists) {
    if (read_only) {
      sqlite::ThrowStoreError(Kind::kNotFound, path,
                              "no such database (a read-only open never creates one); check "
                              "the path");
    }
    if (!fs::is_directory(directory, error)) {
      sqlite::ThrowStoreError(Kind::kIo, path,
                              "its directory " + directory.string() + " does not exist");
    }
  } else {
    const FileHeader header = ReadHeader(path);
    if (!header.empty) {
      CheckOwner(path, header.application_id, header.user_version, /*objects=*/0);
      if (header.user_version > static_cast<std::uint32_t>(sqlite::CurrentSchemaVersion())) {
        ThrowNewerSchema(path, header.user_version);
      }
    }
  }
  if (!read_only) {
    if (exists && !Writable(path, W_OK)) {
      sqlite::ThrowStoreError(Kind::kReadOnly, path, "the file is not writable");
    }
    if (!Writable(directory, W_OK | X_OK)) {
      sqlite::ThrowStoreError(
          Kind::kReadOnly, path,
          "its directory " + directory.string() +
              " is not writable (SQLite keeps its -wal and -shm files there, bopt-gmm its "
              ".locks file)");
    }
  }

  // 2. Open. A WAL-mode database in a directory a reader cannot write needs
  // the immutable flag, which is only safe when no writer can be at work:
  // a writer would have had to create "<path>-wal" there.
  const int flags = (read_only ? SQLITE_OPEN_READONLY
                               : SQLITE_OPEN_READWRITE | (exists ? 0 : SQLITE_OPEN_CREATE)) |
                    SQLITE_OPEN_NOMUTEX;
  auto connection = std::make_unique<Connection>(path, flags, "");
  // No checkpoint at close until the checks pass: closing must not write
  // into a file we are about to refuse.
  sqlite3_db_config(connection->handle(), SQLITE_DBCONFIG_NO_CKPT_ON_CLOSE, 1, nullptr);
  connection->SetBusyTimeout(options.busy_timeout);

  std::int64_t application_id = 0;
  try {
    application_id = connection->QueryInt("PRAGMA application_id", "reading the application id");
  } catch (const TrialStoreError& e) {
    const bool wal_in_unwritable_dir = read_only && !Writable(directory, W_OK | X_OK) &&
                                       !fs::exists(path.string() + "-wal", error);
    if (!wal_in_unwritable_dir) throw;
    connection.reset();
    connection = std::make_unique<Connection>(
        path, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX | SQLITE_OPEN_URI,
        "file:" + UriPath(path) + "?immutable=1");
    connection->SetBusyTimeout(options.busy_timeout);
    application_id = connection->QueryInt("PRAGMA application_id", "reading the application id");
  }

  // 3. The same checks through SQLite (which sees a newer header in the WAL),
  // in one read transaction: another process may be creating the schema right
  // now, and separate reads could see its id before and its tables after.
  connection->Exec("BEGIN", "reading the header");
  const std::int64_t objects =
      connection->QueryInt("SELECT count(*) FROM sqlite_schema", "reading the schema");
  const std::int64_t version =
      connection->QueryInt("PRAGMA user_version", "reading the schema version");
  application_id = connection->QueryInt("PRAGMA application_id", "reading the application id");
  connection->Exec("COMMIT", "reading the header");
  CheckOwner(path, static_cast<std::uint32_t>(application_id), version, objects);
  if (version > sqlite::CurrentSchemaVersion()) ThrowNewerSchema(path, version);
  {
    Statement check(*connection, "PRAGMA quick_check");
    std::string verdict;
    if (check.Step("checking the database")) verdict = check.Text(0);
    if (verdict != "ok") {
      sqlite::ThrowStoreError(Kind::kCorrupt, path, "fails SQLite's integrity check: " + verdict);
    }
  }

  if (read_only) {
    if (version == 0) {
      sqlite::ThrowStoreError(Kind::kCorrupt, path,
                              "is empty: not a bopt-gmm database yet (nothing was stored)");
    }
    if (version < sqlite::CurrentSchemaVersion()) {
      sqlite::ThrowStoreError(Kind::kReadOnly, path,
                              "has schema " + std::to_string(version) + " and needs an upgrade to " +
                                  std::to_string(sqlite::CurrentSchemaVersion()) +
                                  ", which a read-only open cannot do; open it read-write once");
    }
    connection->Exec("PRAGMA query_only = ON", "opening read-only");
    return connection;
  }

  // 4. A write probe that changes nothing: SQLite silently opens a file it
  // may not write read-only, and another writer may hold the lock.
  if (sqlite3_db_readonly(connection->handle(), "main") == 1) {
    sqlite::ThrowStoreError(Kind::kReadOnly, path, "SQLite can only open it read-only");
  }
  connection->Exec("BEGIN IMMEDIATE", "checking that the database can be written");
  connection->Exec("ROLLBACK", "checking that the database can be written");

  // 5. Only now change the file: WAL, durability, schema.
  {
    // Switching a new file to WAL needs it to itself for a moment, and SQLite
    // answers busy at once (without its busy handler) while another process
    // creating the same file reads it; so retry within the busy timeout.
    std::string mode;
    const auto deadline = std::chrono::steady_clock::now() + options.busy_timeout;
    for (;;) {
      try {
        Statement journal(*connection, "PRAGMA journal_mode = WAL");
        if (journal.Step("switching to WAL")) mode = journal.Text(0);
        break;
      } catch (const TrialStoreError& e) {
        if (e.kind() != Kind::kBusy || std::chrono::steady_clock::now() >= deadline) throw;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    }
    if (mode != "wal") {
      sqlite::ThrowStoreError(Kind::kIo, path,
                              "SQLite cannot use write-ahead logging here (journal mode '" + mode +
                                  "'); keep the database on a local disk, not a network file "
                                  "system");
    }
  }
  connection->Exec(options.synchronous == SqliteTrialStoreOptions::Synchronous::kFull
                       ? "PRAGMA synchronous = FULL"
                       : "PRAGMA synchronous = NORMAL",
                   "setting the synchronous mode");
  connection->Exec("PRAGMA foreign_keys = ON", "enabling foreign keys");
  sqlite::Migrate(*connection, static_cast<int>(version), sqlite::Migrations());
  sqlite3_db_config(connection->handle(), SQLITE_DBCONFIG_NO_CKPT_ON_CLOSE, 0, nullptr);
  return connection;
}

}  // namespace

std::unique_ptr<TrialStore> OpenSqliteTrialStore(const SqliteTrialStoreOptions& options) {
  if (options.path.empty()) throw InvalidArgument("OpenSqliteTrialStore: the path is empty");
  if (options.busy_timeout.count() < 0 || options.busy_timeout.count() > INT_MAX) {
    throw InvalidArgument("OpenSqliteTrialStore: busy_timeout " +
                          std::to_string(options.busy_timeout.count()) +
                          " ms must lie in [0, INT_MAX]");
  }
  const bool read_only = options.access == SqliteTrialStoreOptions::Access::kReadOnly;
  return std::make_unique<SqliteTrialStore>(OpenChecked(options), read_only);
}

}  // namespace boptgmm
