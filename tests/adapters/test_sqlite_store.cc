// The SQLite trial store: the TrialStore contract, plus what only a file on
// disk can show — persistence, refusal of files it must not touch (left
// byte-for-byte unchanged), kernel run locks across stores and processes,
// busy handling and schema versions.
//
// CI runs as root, which ignores file permissions. The read-only cases
// therefore run in a forked child that drops to uid/gid 65534 (nobody) when
// the test runs as root; as an ordinary user they run in the child as is.

#include <fcntl.h>
#include <grp.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "../../adapters/sqlite/src/schema.h"
#include "../../adapters/sqlite/src/store_connection.h"
#include "adapters/temp_dir.h"
#include "application/fake_trial_store.h"
#include "boptgmm/adapters/sqlite/sqlite_trial_store.h"
#include "contracts/trial_store_contract.h"

namespace boptgmm {
namespace {

namespace fs = std::filesystem;
using Kind = TrialStoreError::Kind;
using Access = SqliteTrialStoreOptions::Access;
using testing::ReadText;
using testing::TempDir;
using testing::WriteText;
using namespace testing::contract;

// The clock of every read-write store here.
const testing::FakeClock kClock;

std::unique_ptr<TrialStore> Open(const fs::path& path, Access access = Access::kReadWrite,
                                 std::chrono::milliseconds busy = std::chrono::milliseconds(2000)) {
  return OpenSqliteTrialStore(SqliteTrialStoreOptions{
      .path = path, .access = access, .busy_timeout = busy, .clock = &kClock});
}

// The kind an open throws, or nullopt when it succeeds.
std::optional<Kind> OpenFailure(const fs::path& path, Access access, std::string* message) {
  try {
    Open(path, access);
    return std::nullopt;
  } catch (const TrialStoreError& e) {
    if (message != nullptr) *message = e.what();
    return e.kind();
  }
}

// A raw connection for setting up what the store must cope with.
class RawDb {
 public:
  explicit RawDb(const fs::path& path) {
    REQUIRE(sqlite3_open(path.c_str(), &db_) == SQLITE_OK);
    sqlite3_busy_timeout(db_, 2000);
  }
  ~RawDb() { sqlite3_close(db_); }
  RawDb(const RawDb&) = delete;
  RawDb& operator=(const RawDb&) = delete;

  void Exec(const std::string& sql) {
    char* error = nullptr;
    const int rc = sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &error);
    INFO(sql << ": " << (error ? error : ""));
    sqlite3_free(error);
    REQUIRE(rc == SQLITE_OK);
  }
  std::int64_t Int(const std::string& sql) {
    sqlite3_stmt* statement = nullptr;
    REQUIRE(sqlite3_prepare_v2(db_, sql.c_str(), -1, &statement, nullptr) == SQLITE_OK);
    REQUIRE(sqlite3_step(statement) == SQLITE_ROW);
    const std::int64_t value = sqlite3_column_int64(statement, 0);
    sqlite3_finalize(statement);
    return value;
  }

 private:
  sqlite3* db_ = nullptr;
};

// A database with one run holding trials, evaluations and episodes, closed.
void FillDatabase(const fs::path& path, int episodes = 3) {
  const auto store = Open(path);
  store->CreateRun(MakeRun("run", std::numeric_limits<std::uint64_t>::max()));
  store->AddTrial("run", MakeTrial(0, AwkwardVector(), episodes));
  for (int i = 0; i < episodes; ++i) {
    store->AddEpisode("run", MakeEpisode(EpisodeSet::kTraining, 0, i, 1000 + i));
  }
  store->CompleteTrial("run", 0, 2, -0.0);
  store->AddEvaluation("run", EvaluationRecord{.number = 0,
                                               .trial = -1,
                                               .update = Eigen::VectorXd(),
                                               .training_episodes = episodes,
                                               .episodes = 2,
                                               .successes = 0,
                                               .status = EvaluationStatus::kPending});
  store->AddEpisode("run", MakeEpisode(EpisodeSet::kEvaluation, 0, 1, 7));
  store->SetRunStatus("run", RunStatus::kInterrupted, 12.5, "interrupted by the user");
}

// Runs `body` in a forked child, as uid/gid 65534 when this process is root
// (so file permissions apply), and returns its exit code; nullopt when the
// privileges cannot be dropped (the caller skips).
std::optional<int> InUnprivilegedChild(const std::function<int()>& body) {
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    if (::geteuid() == 0) {
      if (::setgroups(0, nullptr) != 0 || ::setgid(65534) != 0 || ::setuid(65534) != 0) {
        ::_exit(99);
      }
    }
    int code = 3;
    try {
      code = body();
    } catch (...) {
      code = 2;
    }
    ::_exit(code);
  }
  int status = 0;
  REQUIRE(::waitpid(pid, &status, 0) == pid);
  REQUIRE(WIFEXITED(status));
  if (WEXITSTATUS(status) == 99) return std::nullopt;
  return WEXITSTATUS(status);
}

// Exit codes of the child bodies: 0 opened, 10 + kind on TrialStoreError,
// 5 when the message lacks `expected`.
int OpenCode(const fs::path& path, Access access, const std::string& expected = "") {
  try {
    const auto store = Open(path, access);
    return store->ListRuns().size() == 1 ? 0 : 4;
  } catch (const TrialStoreError& e) {
    if (std::string(e.what()).find(expected) == std::string::npos) {
      std::fprintf(stderr, "message lacks '%s': %s\n", expected.c_str(), e.what());
      return 5;
    }
    return 10 + static_cast<int>(e.kind());
  }
}

TEST_CASE("SqliteTrialStore keeps the TrialStore contract", "[adapters][sqlite]") {
  const TempDir dir;
  testing::CheckTrialStoreContract([&](const Clock& clock) {
    return OpenSqliteTrialStore({.path = dir / "runs.db", .clock = &clock});
  });
}

TEST_CASE("SqliteTrialStore keeps everything across a reopen", "[adapters][sqlite]") {
  const TempDir dir;
  const fs::path path = dir / "runs.db";
  FillDatabase(path);
  const RunHistory written = Open(path)->LoadHistory("run");
  CHECK(written.run.status == RunStatus::kInterrupted);
  CHECK(written.run.definition.seed == std::numeric_limits<std::uint64_t>::max());
  CHECK(std::signbit(written.trials[0].cost));  // -0.0 survives
  REQUIRE(written.episodes.size() == 4);
  CHECK(written.episodes[3].set == EpisodeSet::kEvaluation);

  // A second reopen reads the same bits, and the file is at schema 3.
  const RunHistory reread = Open(path)->LoadHistory("run");
  CHECK(SameHistory(reread, written));
  RawDb raw(path);
  CHECK(raw.Int("PRAGMA user_version") == 3);
  CHECK(raw.Int("SELECT count(*) FROM schema_version WHERE version IN (1, 2, 3)") == 3);
  CHECK(raw.Int("PRAGMA application_id") == 0x42474D4D);
  CHECK(raw.Int("SELECT count(*) FROM episodes") == 4);
}

TEST_CASE("SqliteTrialStore read-only access reads and never writes", "[adapters][sqlite]") {
  const TempDir dir;
  const fs::path path = dir / "runs.db";
  FillDatabase(path);
  const std::string bytes = ReadText(path);
  const RunHistory expected = Open(path)->LoadHistory("run");
  const std::vector<std::string> entries = dir.Entries();
  {
    const auto store = Open(path, Access::kReadOnly);
    CHECK(SameHistory(store->LoadHistory("run"), expected));
    CHECK(store->ListRuns().size() == 1);
    CHECK_FALSE(store->IsRunLocked("run"));  // no lock file: nobody ever locked
    const auto refuses = [&](const std::function<void()>& call) {
      try {
        call();
        FAIL("no exception");
      } catch (const TrialStoreError& e) {
        CHECK(e.kind() == Kind::kReadOnly);
        CHECK(std::string(e.what()).find(path.string()) != std::string::npos);
      }
    };
    refuses([&] { store->LockRun("run"); });
    refuses([&] { store->CreateRun(MakeRun("other")); });
    refuses([&] { store->AddTrial("run", MakeTrial(1, Eigen::VectorXd())); });
    refuses([&] { store->SetRunStatus("run", RunStatus::kFinished, 1.0, ""); });
  }
  CHECK(ReadText(path) == bytes);
  // A WAL reader that cannot checkpoint leaves SQLite's -wal (empty) and
  // -shm (an index, no data) behind; the next writer reuses and removes them.
  CHECK(entries == std::vector<std::string>{"runs.db"});
  CHECK(dir.Entries() == std::vector<std::string>{"runs.db", "runs.db-shm", "runs.db-wal"});
  CHECK(fs::file_size(path.string() + "-wal") == 0);
  Open(path)->ListRuns();
  CHECK(dir.Entries() == entries);

  std::string message;
  CHECK(OpenFailure(dir / "absent.db", Access::kReadOnly, &message) == Kind::kNotFound);
  CHECK(message.find("absent.db") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "absent.db"));
}

TEST_CASE("SqliteTrialStore refuses files that are not its databases and leaves them unchanged",
          "[adapters][sqlite]") {
  const TempDir dir;
  const fs::path path = dir / "runs.db";
  std::string bytes;
  SECTION("garbage") {
    std::string garbage(4096, '\0');
    for (std::size_t i = 0; i < garbage.size(); ++i) garbage[i] = static_cast<char>(i * 37 + 11);
    WriteText(path, garbage);
  }
  SECTION("a file shorter than an SQLite header") { WriteText(path, "SQLite format"); }
  SECTION("a truncated database") {
    FillDatabase(path, 40);
    const std::string whole = ReadText(path);
    REQUIRE(whole.size() > 8192);
    WriteText(path, whole.substr(0, whole.size() / 2 + 100));
  }
  SECTION("a damaged page") {
    FillDatabase(path, 40);
    std::string whole = ReadText(path);
    REQUIRE(whole.size() > 3 * 4096);
    for (std::size_t i = 2 * 4096; i < 2 * 4096 + 200; ++i) whole[i] = '\x5A';
    WriteText(path, whole);
  }
  SECTION("another program's SQLite database") {
    RawDb raw(path);
    raw.Exec("CREATE TABLE photos (id INTEGER PRIMARY KEY, name TEXT)");
  }
  SECTION("another program's application id") {
    RawDb raw(path);
    raw.Exec("PRAGMA application_id = 1234; CREATE TABLE t (x)");
  }
  bytes = ReadText(path);
  for (const Access access : {Access::kReadWrite, Access::kReadOnly}) {
    std::string message;
    CHECK(OpenFailure(path, access, &message) == Kind::kCorrupt);
    INFO(message);
    CHECK(message.find(path.string()) != std::string::npos);
    CHECK(ReadText(path) == bytes);
  }
  // Reading a WAL-mode file makes SQLite create an empty -wal; it holds nothing.
  CHECK((!fs::exists(path.string() + "-wal") || fs::file_size(path.string() + "-wal") == 0));
  CHECK_FALSE(fs::exists(path.string() + ".locks"));
}

TEST_CASE("SqliteTrialStore refuses a newer schema and leaves the file unchanged",
          "[adapters][sqlite]") {
  const TempDir dir;
  const fs::path path = dir / "runs.db";
  FillDatabase(path);
  {
    RawDb raw(path);
    raw.Exec("PRAGMA user_version = 7");
  }
  const std::string bytes = ReadText(path);
  for (const Access access : {Access::kReadWrite, Access::kReadOnly}) {
    std::string message;
    CHECK(OpenFailure(path, access, &message) == Kind::kNewerSchema);
    CHECK(message.find("schema 7, this build reads <= 3") != std::string::npos);
    CHECK(message.find(path.string()) != std::string::npos);
    CHECK(ReadText(path) == bytes);
  }
}

TEST_CASE("SqliteTrialStore migrates in one transaction and keeps the data",
          "[adapters][sqlite]") {
  const TempDir dir;
  const fs::path path = dir / "runs.db";

  SECTION("an empty file becomes a version-3 database") {
    WriteText(path, "");
    Open(path)->CreateRun(MakeRun("run"));
    RawDb raw(path);
    CHECK(raw.Int("PRAGMA user_version") == 3);
    CHECK(raw.Int("SELECT count(*) FROM runs") == 1);
  }

  SECTION("an SQLite file without tables is adopted") {
    {
      RawDb raw(path);
      raw.Exec("CREATE TABLE t (x); DROP TABLE t");
    }
    REQUIRE(fs::file_size(path) > 0);
    Open(path)->CreateRun(MakeRun("run"));
    CHECK(Open(path)->ListRuns().size() == 1);
  }

  SECTION("a further step runs after the stored version, atomically") {
    FillDatabase(path);
    std::vector<sqlite::Migration> steps(sqlite::Migrations().begin(),
                                         sqlite::Migrations().end());
    REQUIRE(steps.size() == 3);
    // A step that fails half-way leaves version and data as they were.
    steps.push_back({"add a column, then fail",
                     "ALTER TABLE runs ADD COLUMN note TEXT NOT NULL DEFAULT '';"
                     "INSERT INTO no_such_table VALUES (1)"});
    {
      sqlite::Connection connection(path, SQLITE_OPEN_READWRITE);
      CHECK_THROWS_AS(sqlite::Migrate(connection, 3, steps, "2026-12-14T09:00:00Z"),
                      TrialStoreError);
    }
    {
      RawDb raw(path);
      CHECK(raw.Int("PRAGMA user_version") == 3);
      CHECK(raw.Int("SELECT count(*) FROM pragma_table_info('runs') WHERE name = 'note'") == 0);
    }
    steps.back() = {"add a note column", "ALTER TABLE runs ADD COLUMN note TEXT NOT NULL DEFAULT ''"};
    {
      sqlite::Connection connection(path, SQLITE_OPEN_READWRITE);
      sqlite::Migrate(connection, 3, steps, "2026-12-14T09:00:00Z");
    }
    RawDb raw(path);
    CHECK(raw.Int("PRAGMA user_version") == 4);
    CHECK(raw.Int("SELECT count(*) FROM schema_version") == 4);
    CHECK(raw.Int("SELECT count(*) FROM schema_version WHERE version = 4 AND "
                  "description = 'add a note column' AND "
                  "applied_utc = '2026-12-14T09:00:00Z'") == 1);
    CHECK(raw.Int("SELECT count(*) FROM episodes") == 4);
    CHECK(raw.Int("SELECT count(*) FROM pragma_table_info('runs') WHERE name = 'note'") == 1);
    // This build reads schema 3 at most.
    CHECK(OpenFailure(path, Access::kReadWrite, nullptr) == Kind::kNewerSchema);
  }
}

TEST_CASE("SqliteTrialStore reads a schema-1 file as it is and upgrades it when writing",
          "[adapters][sqlite]") {
  const TempDir dir;
  const fs::path path = dir / "runs.db";
  FillDatabase(path);
  const RunHistory written = Open(path)->LoadHistory("run");
  {
    // What bopt-gmm before aborted episodes wrote.
    RawDb raw(path);
    raw.Exec("ALTER TABLE episodes DROP COLUMN measured_progress; DROP TABLE aborted_episodes; "
             "DELETE FROM schema_version WHERE version >= 2; PRAGMA user_version = 1");
  }
  const std::string bytes = ReadText(path);
  {
    const auto reader = OpenSqliteTrialStoreReader(path);
    const RunHistory read = reader->LoadHistory("run");
    CHECK(read.aborted.empty());
    CHECK(read.episodes.size() == written.episodes.size());
  }
  CHECK(ReadText(path) == bytes);  // a reader changes nothing

  {
    const auto store = Open(path);
    EpisodeRecord attempt;
    attempt.set = EpisodeSet::kEvaluation;  // evaluation 0 episode 0 is not stored yet
    attempt.owner = 0;
    attempt.index = 0;
    attempt.seed = 77;
    attempt.reason = EpisodeStatus::kAborted;
    attempt.steps = 12;
    attempt.final_progress = std::numeric_limits<double>::quiet_NaN();
    attempt.message = "robot lost";
    store->AddAbortedEpisode("run", attempt);
    const RunHistory upgraded = store->LoadHistory("run");
    REQUIRE(upgraded.aborted.size() == 1);
    CHECK(upgraded.aborted[0].message == "robot lost");
    CHECK(std::isnan(upgraded.aborted[0].final_progress));
    CHECK(std::isnan(upgraded.aborted[0].measured_progress));
    CHECK(upgraded.episodes.size() == written.episodes.size());
    CHECK(upgraded.trials.size() == written.trials.size());
  }
  RawDb raw(path);
  CHECK(raw.Int("PRAGMA user_version") == 3);
  CHECK(raw.Int("SELECT count(*) FROM schema_version WHERE version IN (2, 3)") == 2);
  CHECK(raw.Int("SELECT count(*) FROM sqlite_schema WHERE name = 'aborted_episodes'") == 1);
  CHECK(raw.Int("SELECT count(*) FROM pragma_table_info('episodes') WHERE name = "
                "'measured_progress'") == 1);
}

// What bopt-gmm before measured progress wrote: schema 2.
void DowngradeToSchema2(const fs::path& path) {
  RawDb raw(path);
  raw.Exec("ALTER TABLE episodes DROP COLUMN measured_progress; "
           "ALTER TABLE aborted_episodes DROP COLUMN measured_progress; "
           "DELETE FROM schema_version WHERE version = 3; PRAGMA user_version = 2");
}

EpisodeRecord AbortedAttempt(int index, double measured) {
  EpisodeRecord attempt;
  attempt.set = EpisodeSet::kEvaluation;
  attempt.owner = 0;
  attempt.index = index;
  attempt.seed = 70 + static_cast<std::uint64_t>(index);
  attempt.reason = EpisodeStatus::kAborted;
  attempt.steps = 9;
  attempt.final_progress = 0.25;
  attempt.measured_progress = measured;
  attempt.message = "success sensor: moving_tag_not_seen in 5 of 5 frames for more than 2 s";
  return attempt;
}

TEST_CASE("SqliteTrialStore keeps measured progress in a nullable column, NaN as NULL",
          "[adapters][sqlite]") {
  const TempDir dir;
  const fs::path path = dir / "runs.db";
  FillDatabase(path);
  Open(path)->AddAbortedEpisode("run", AbortedAttempt(0, 1.0 / 3.0));
  const RunHistory read = Open(path)->LoadHistory("run");
  REQUIRE(read.episodes.size() == 4);
  CHECK(std::isnan(read.episodes[0].measured_progress));
  CHECK(std::signbit(read.episodes[1].measured_progress));  // -0.0 survives
  CHECK(read.episodes[1].measured_progress == 0.0);
  CHECK(SameBits(read.episodes[2].measured_progress, 1.0 / 7.0));
  REQUIRE(read.aborted.size() == 1);
  CHECK(SameBits(read.aborted[0].measured_progress, 1.0 / 3.0));
  RawDb raw(path);
  CHECK(raw.Int("SELECT count(*) FROM episodes WHERE measured_progress IS NULL") == 1);
  CHECK(raw.Int("SELECT count(*) FROM episodes WHERE typeof(measured_progress) = 'real'") == 3);
  CHECK(raw.Int("SELECT count(*) FROM aborted_episodes WHERE measured_progress IS NOT NULL") == 1);
}

TEST_CASE("SqliteTrialStore reads a schema-2 file as it is and upgrades it when writing",
          "[adapters][sqlite]") {
  const TempDir dir;
  const fs::path path = dir / "runs.db";
  FillDatabase(path);
  Open(path)->AddAbortedEpisode("run", AbortedAttempt(0, 0.5));
  RunHistory written = Open(path)->LoadHistory("run");
  DowngradeToSchema2(path);
  // The old file holds no measurements: they read as not measured.
  for (EpisodeRecord& episode : written.episodes) {
    episode.measured_progress = std::numeric_limits<double>::quiet_NaN();
  }
  written.aborted[0].measured_progress = std::numeric_limits<double>::quiet_NaN();
  const std::string bytes = ReadText(path);
  {
    const RunHistory read = OpenSqliteTrialStoreReader(path)->LoadHistory("run");
    CHECK(SameHistory(read, written));
  }
  CHECK(ReadText(path) == bytes);  // a reader changes nothing

  {
    const auto store = Open(path);
    store->AddAbortedEpisode("run", AbortedAttempt(0, -0.75));
    const RunHistory upgraded = store->LoadHistory("run");
    REQUIRE(upgraded.aborted.size() == 2);
    CHECK(SameEpisode(upgraded.aborted[0], written.aborted[0]));
    CHECK(SameBits(upgraded.aborted[1].measured_progress, -0.75));
    REQUIRE(upgraded.episodes.size() == written.episodes.size());
    for (std::size_t i = 0; i < upgraded.episodes.size(); ++i) {
      CHECK(SameEpisode(upgraded.episodes[i], written.episodes[i]));
    }
  }
  RawDb raw(path);
  CHECK(raw.Int("PRAGMA user_version") == 3);
  CHECK(raw.Int("SELECT count(*) FROM schema_version WHERE version = 3 AND description = 'add "
                "measured_progress to episodes and aborted_episodes'") == 1);
  CHECK(raw.Int("SELECT count(*) FROM pragma_table_info('aborted_episodes') WHERE name = "
                "'measured_progress'") == 1);
  CHECK(raw.Int("SELECT count(*) FROM episodes WHERE measured_progress IS NULL") == 4);
}

TEST_CASE("SqliteTrialStore reports stored rows that do not decode as kCorrupt",
          "[adapters][sqlite]") {
  const TempDir dir;
  const fs::path path = dir / "runs.db";
  FillDatabase(path);
  std::string damage;
  std::string where;
  SECTION("an unknown trial status") {
    // The schema's CHECK constraints make SQLite's quick_check at open catch it.
    damage = "UPDATE trials SET status = 'bogus'";
    where = "CHECK constraint failed in trials";
  }
  SECTION("a seed that is not a number, in the runs table") {
    damage = "UPDATE runs SET seed = '18446744073709551616'";
    where = "table runs, run 'run': seed '18446744073709551616' is not a decimal number";
  }
  SECTION("an update blob of the wrong length") {
    damage = "UPDATE trials SET update_vector = x'0102030405'";
    where = "not a multiple of 8";
  }
  SECTION("a seed that is not a number") {
    damage = "UPDATE episodes SET seed = '-5' WHERE idx = 1";
    where = "table episodes, run 'run' training 0 episode 1";
  }
  SECTION("a positions blob that does not match its shape") {
    damage = "UPDATE episodes SET positions_rows = 4 WHERE idx = 0 AND episode_set = 'training'";
    where = "positions has 72 bytes, not 4 x 3 doubles";
  }
  SECTION("a base policy blob of the wrong length") {
    damage = "UPDATE runs SET policy = substr(policy, 1, 40)";
    where = "table runs, run 'run'";
  }
  {
    RawDb raw(path);
    raw.Exec("PRAGMA ignore_check_constraints = ON; " + damage);
  }
  try {
    Open(path)->LoadHistory("run");
    FAIL("no exception");
  } catch (const TrialStoreError& e) {
    INFO(e.what());
    CHECK(e.kind() == Kind::kCorrupt);
    CHECK(std::string(e.what()).find(where) != std::string::npos);
    CHECK(std::string(e.what()).find(path.string()) != std::string::npos);
  }
}

TEST_CASE("SqliteTrialStore refuses to write where it may not, leaving the file unchanged",
          "[adapters][sqlite]") {
  const TempDir dir;
  const fs::path sub = dir / "data";
  fs::create_directory(sub);
  const fs::path path = sub / "runs.db";
  FillDatabase(path);
  const std::string bytes = ReadText(path);

  SECTION("a read-only file") {
    fs::permissions(dir.path(), fs::perms::all);
    fs::permissions(sub, fs::perms::all);
    fs::permissions(path, fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read);
    const std::optional<int> read_write = InUnprivilegedChild(
        [&] { return OpenCode(path, Access::kReadWrite, "the file is not writable"); });
    if (!read_write) {
      WARN("cannot drop root privileges here; skipped");
      return;
    }
    CHECK(*read_write == 10 + static_cast<int>(Kind::kReadOnly));
    CHECK(InUnprivilegedChild([&] { return OpenCode(path, Access::kReadOnly); }) == 0);
  }
  SECTION("a read-only directory") {
    fs::permissions(dir.path(), fs::perms::all);
    fs::permissions(path, fs::perms::all);
    fs::permissions(sub, fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                             fs::perms::group_exec | fs::perms::others_read |
                             fs::perms::others_exec);
    const std::optional<int> read_write = InUnprivilegedChild([&] {
      return OpenCode(path, Access::kReadWrite, "its directory " + sub.string() + " is not writable");
    });
    if (!read_write) {
      WARN("cannot drop root privileges here; skipped");
      return;
    }
    CHECK(*read_write == 10 + static_cast<int>(Kind::kReadOnly));
    // Reports still work: SQLite reads the WAL-mode file as immutable.
    CHECK(InUnprivilegedChild([&] { return OpenCode(path, Access::kReadOnly); }) == 0);
    fs::permissions(sub, fs::perms::all);
  }
  CHECK(ReadText(path) == bytes);
  CHECK_FALSE(fs::exists(path.string() + ".locks"));
}

TEST_CASE("SqliteTrialStore open reports a missing directory and a directory as kIo",
          "[adapters][sqlite]") {
  const TempDir dir;
  CHECK(OpenFailure(dir / "no" / "runs.db", Access::kReadWrite, nullptr) == Kind::kIo);
  CHECK(OpenFailure(dir.path(), Access::kReadWrite, nullptr) == Kind::kIo);
  CHECK_THROWS_AS(Open(""), InvalidArgument);
  CHECK_THROWS_AS(Open(dir / "x.db", Access::kReadWrite, std::chrono::milliseconds(-1)),
                  InvalidArgument);
}

TEST_CASE("SqliteTrialStore run locks hold across stores in one process", "[adapters][sqlite]") {
  const TempDir dir;
  const fs::path path = dir / "runs.db";
  const auto first = Open(path);
  const auto second = Open(path);
  first->CreateRun(MakeRun("run"));
  first->CreateRun(MakeRun("other"));
  {
    const auto lock = first->LockRun("run");
    CHECK(second->IsRunLocked("run"));
    CHECK_FALSE(second->IsRunLocked("other"));
    CHECK(Open(path, Access::kReadOnly)->IsRunLocked("run"));
    try {
      second->LockRun("run");
      FAIL("no exception");
    } catch (const TrialStoreError& e) {
      INFO(e.what());
      CHECK(e.kind() == Kind::kLocked);
      const std::string message = e.what();
      CHECK(message.find("run 'run' is being written by pid " + std::to_string(::getpid()) +
                         " on host ") != std::string::npos);
      CHECK(message.find(" since 20") != std::string::npos);
      CHECK(message.find(path.string()) != std::string::npos);
    }
    const auto other = second->LockRun("other");
    CHECK(first->IsRunLocked("other"));
  }
  CHECK_FALSE(second->IsRunLocked("run"));
  CHECK_FALSE(first->IsRunLocked("other"));
  const auto taken = second->LockRun("run");
  CHECK(first->IsRunLocked("run"));
  RawDb raw(path);
  CHECK(raw.Int("SELECT pid FROM run_holders WHERE run = (SELECT id FROM runs WHERE name = 'run')") ==
        ::getpid());
}

TEST_CASE("SqliteTrialStore run lock outlives neither its process nor its handle",
          "[adapters][sqlite]") {
  const TempDir dir;
  const fs::path path = dir / "runs.db";
  Open(path)->CreateRun(MakeRun("run"));
  const bool by_signal = GENERATE(false, true);
  INFO((by_signal ? "SIGKILL" : "_exit"));

  std::array<int, 2> locked{};
  std::array<int, 2> release{};
  REQUIRE(::pipe(locked.data()) == 0);
  REQUIRE(::pipe(release.data()) == 0);
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    // Takes the lock, tells the parent, then dies without releasing it.
    char byte = 'L';
    try {
      const auto store = Open(path);
      auto lock = store->LockRun("run").release();  // never destroyed
      (void)lock;
      (void)!::write(locked[1], &byte, 1);
    } catch (...) {
      byte = 'E';
      (void)!::write(locked[1], &byte, 1);
    }
    (void)!::read(release[0], &byte, 1);
    ::_exit(0);
  }
  char byte = 0;
  REQUIRE(::read(locked[0], &byte, 1) == 1);
  REQUIRE(byte == 'L');
  const auto store = Open(path);
  CHECK(store->IsRunLocked("run"));
  try {
    store->LockRun("run");
    FAIL("no exception");
  } catch (const TrialStoreError& e) {
    CHECK(e.kind() == Kind::kLocked);
    CHECK(std::string(e.what()).find("pid " + std::to_string(child)) != std::string::npos);
  }
  if (by_signal) {
    ::kill(child, SIGKILL);
  } else {
    (void)!::write(release[1], &byte, 1);
  }
  int status = 0;
  REQUIRE(::waitpid(child, &status, 0) == child);
  for (const int fd : {locked[0], locked[1], release[0], release[1]}) ::close(fd);

  CHECK_FALSE(store->IsRunLocked("run"));
  const auto lock = store->LockRun("run");
  CHECK(lock != nullptr);
}

TEST_CASE("SqliteTrialStore reports a busy database as kBusy and changes nothing",
          "[adapters][sqlite]") {
  const TempDir dir;
  const fs::path path = dir / "runs.db";
  const auto store = Open(path, Access::kReadWrite, std::chrono::milliseconds(50));
  store->CreateRun(MakeRun("run"));
  RawDb other(path);
  other.Exec("BEGIN IMMEDIATE");
  try {
    store->AddTrial("run", MakeTrial(0, Eigen::VectorXd()));
    FAIL("no exception");
  } catch (const TrialStoreError& e) {
    INFO(e.what());
    CHECK(e.kind() == Kind::kBusy);
    CHECK(std::string(e.what()).find("run 'run' trial 0") != std::string::npos);
    CHECK(std::string(e.what()).find("50 ms") != std::string::npos);
  }
  // WAL: readers are not blocked by the writer.
  CHECK(store->LoadHistory("run").trials.empty());
  try {
    Open(path, Access::kReadWrite, std::chrono::milliseconds(50));
    FAIL("no exception");
  } catch (const TrialStoreError& e) {
    CHECK(e.kind() == Kind::kBusy);
  }
  other.Exec("ROLLBACK");
  store->AddTrial("run", MakeTrial(0, Eigen::VectorXd()));
  CHECK(store->LoadHistory("run").trials.size() == 1);
}

TEST_CASE("SqliteTrialStore maps SQLite's result codes to the port's kinds", "[adapters][sqlite]") {
  CHECK(sqlite::KindOfResult(SQLITE_FULL) == Kind::kFull);
  CHECK(sqlite::KindOfResult(SQLITE_BUSY) == Kind::kBusy);
  CHECK(sqlite::KindOfResult(SQLITE_BUSY_SNAPSHOT) == Kind::kBusy);
  CHECK(sqlite::KindOfResult(SQLITE_LOCKED) == Kind::kBusy);
  CHECK(sqlite::KindOfResult(SQLITE_CORRUPT) == Kind::kCorrupt);
  CHECK(sqlite::KindOfResult(SQLITE_NOTADB) == Kind::kCorrupt);
  CHECK(sqlite::KindOfResult(SQLITE_READONLY) == Kind::kReadOnly);
  CHECK(sqlite::KindOfResult(SQLITE_READONLY_DIRECTORY) == Kind::kReadOnly);
  CHECK(sqlite::KindOfResult(SQLITE_CONSTRAINT_PRIMARYKEY) == Kind::kExists);
  CHECK(sqlite::KindOfResult(SQLITE_CONSTRAINT_UNIQUE) == Kind::kExists);
  CHECK(sqlite::KindOfResult(SQLITE_CONSTRAINT_FOREIGNKEY) == Kind::kNotFound);
  CHECK(sqlite::KindOfResult(SQLITE_IOERR_WRITE) == Kind::kIo);
  CHECK(sqlite::KindOfResult(SQLITE_CANTOPEN) == Kind::kIo);
}

TEST_CASE("SqliteTrialStore write failing part-way stores nothing of the call",
          "[adapters][sqlite]") {
  // A file-size limit makes SQLite's WAL append fail part-way, as a full disk
  // does. (It surfaces as SQLITE_IOERR_WRITE rather than SQLITE_FULL, so the
  // kind is kIo here; ENOSPC gives SQLITE_FULL -> kFull, checked above.) Set
  // in a child, so this process is unaffected.
  const TempDir dir;
  const fs::path path = dir / "runs.db";
  FillDatabase(path);
  const RunHistory before = Open(path)->LoadHistory("run");
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    int code = 3;
    try {
      ::signal(SIGXFSZ, SIG_IGN);
      const auto store = Open(path);
      store->AddTrial("run", MakeTrial(1, Eigen::VectorXd(), 1));
      const rlimit limit{static_cast<rlim_t>(256 * 1024), static_cast<rlim_t>(256 * 1024)};
      ::setrlimit(RLIMIT_FSIZE, &limit);
      EpisodeRecord big = MakeEpisode(EpisodeSet::kTraining, 1, 0, 5);
      big.positions = Eigen::MatrixXd::Constant(40000, 3, 0.5);  // ~1 MB
      store->AddEpisode("run", big);
      code = 1;
    } catch (const TrialStoreError& e) {
      code = 10 + static_cast<int>(e.kind());

    } catch (...) {
      code = 2;
    }
    ::_exit(code);
  }
  int status = 0;
  REQUIRE(::waitpid(child, &status, 0) == child);
  REQUIRE(WIFEXITED(status));
  const int code = WEXITSTATUS(status);
  CHECK((code == 10 + static_cast<int>(Kind::kFull) || code == 10 + static_cast<int>(Kind::kIo)));
  const RunHistory after = Open(path)->LoadHistory("run");
  CHECK(after.episodes.size() == before.episodes.size());
  REQUIRE(after.trials.size() == 2);  // committed before the disk "filled"
  CHECK(after.trials[1].number == 1);
}

TEST_CASE("SqliteTrialStore lock handle may outlive its store", "[adapters][sqlite]") {
  const TempDir dir;
  const fs::path path = dir / "runs.db";
  Open(path)->CreateRun(MakeRun("run"));
  std::unique_ptr<RunLock> lock = Open(path)->LockRun("run");
  CHECK(Open(path)->IsRunLocked("run"));
  lock.reset();
  CHECK_FALSE(Open(path)->IsRunLocked("run"));
  RawDb raw(path);
  CHECK(raw.Int("SELECT count(*) FROM run_holders") == 0);
}

std::string TextPragma(sqlite::Connection& db, const char* sql) {
  sqlite::Statement statement(db, sql);
  REQUIRE(statement.Step(sql));
  return statement.Text(0);
}

TEST_CASE("SqliteTrialStore opens with the durability and isolation settings the docs promise",
          "[adapters][sqlite]") {
  const TempDir dir;
  const fs::path path = dir / "runs.db";
  // Defaults only: what `optimize` gets unless asked otherwise.
  const auto store = OpenSqliteTrialStore({.path = path, .clock = &kClock});
  store->CreateRun(MakeRun("run"));
  sqlite::Connection& db = sqlite::StoreConnection(*store);
  CHECK(TextPragma(db, "PRAGMA journal_mode") == "wal");
  CHECK(db.QueryInt("PRAGMA synchronous", "") == 2);  // FULL: a commit survives a power cut
  CHECK(db.QueryInt("PRAGMA busy_timeout", "") == 5000);
  CHECK(db.QueryInt("PRAGMA foreign_keys", "") == 1);
  CHECK(db.QueryInt("PRAGMA query_only", "") == 0);
  CHECK(TextPragma(db, "PRAGMA locking_mode") == "normal");  // other processes may read
  int no_checkpoint_on_close = -1;
  sqlite3_db_config(db.handle(), SQLITE_DBCONFIG_NO_CKPT_ON_CLOSE, -1, &no_checkpoint_on_close);
  CHECK(no_checkpoint_on_close == 0);  // a clean close folds the WAL back
  CHECK(sqlite3_get_autocommit(db.handle()) == 1);  // no transaction left open

  // WAL is a property of the file: bytes 18 and 19 of the header are 2.
  const std::string header = ReadText(path).substr(0, 100);
  CHECK(header[18] == 2);
  CHECK(header[19] == 2);

  const auto normal = OpenSqliteTrialStore(
      {.path = path, .synchronous = SqliteTrialStoreOptions::Synchronous::kNormal, .clock = &kClock});
  CHECK(sqlite::StoreConnection(*normal).QueryInt("PRAGMA synchronous", "") == 1);
  CHECK(sqlite::StoreConnection(*normal).QueryInt("PRAGMA foreign_keys", "") == 1);

  const auto reader = OpenSqliteTrialStoreReader(path);
  sqlite::Connection& read = sqlite::StoreConnection(*reader);
  CHECK(read.QueryInt("PRAGMA query_only", "") == 1);
  CHECK(sqlite3_db_readonly(read.handle(), "main") == 1);
  CHECK(read.QueryInt("PRAGMA busy_timeout", "") == 5000);
  CHECK(reader->ListRuns().size() == 1);
  CHECK(sqlite3_get_autocommit(read.handle()) == 1);
}

TEST_CASE("SqliteTrialStore commits every write before it returns, refused ones rolled back",
          "[adapters][sqlite]") {
  const TempDir dir;
  const fs::path path = dir / "runs.db";
  const auto store = Open(path);
  sqlite::Connection& db = sqlite::StoreConnection(*store);
  RawDb other(path);
  const auto rows = [&] {
    return other.Int("SELECT (SELECT count(*) FROM runs) + (SELECT count(*) FROM trials) + "
                     "(SELECT count(*) FROM evaluations) + (SELECT count(*) FROM episodes) + "
                     "(SELECT count(*) FROM trials WHERE status = 'complete') + "
                     "(SELECT count(*) FROM evaluations WHERE status = 'complete') + "
                     "(SELECT count(*) FROM runs WHERE status = 'finished')");
  };
  const std::vector<std::function<void()>> writes = {
      [&] { store->CreateRun(MakeRun("run")); },
      [&] { store->AddTrial("run", MakeTrial(0, Vector({0.5}), 1)); },
      [&] { store->AddEpisode("run", MakeEpisode(EpisodeSet::kTraining, 0, 0, 1)); },
      [&] { store->CompleteTrial("run", 0, 1, 0.0); },
      [&] { store->AddEvaluation("run", MakeEvaluation(0, 1)); },
      [&] { store->CompleteEvaluation("run", 0, 1); },
      [&] { store->SetRunStatus("run", RunStatus::kFinished, 1.0, ""); },
  };
  for (std::size_t i = 0; i < writes.size(); ++i) {
    INFO("write " << i);
    writes[i]();
    // Another connection sees it at once: committed, not merely written.
    CHECK(rows() == static_cast<std::int64_t>(i + 1));
    CHECK(sqlite3_get_autocommit(db.handle()) == 1);
  }
  RequireStoreError(*store, Kind::kExists, "run",
                    [&] { store->AddTrial("run", MakeTrial(0, Vector({0.5}), 1)); });
  CHECK(sqlite3_get_autocommit(db.handle()) == 1);
  CHECK_THROWS_AS(store->CompleteTrial("run", 0, 1, 0.0), InvalidArgument);  // not pending
  CHECK(sqlite3_get_autocommit(db.handle()) == 1);
  CHECK(rows() == static_cast<std::int64_t>(writes.size()));
}

TEST_CASE("SqliteTrialStore refuses a database cut short or padded by a few bytes, unchanged",
          "[adapters][sqlite]") {
  const TempDir dir;
  const fs::path path = dir / "runs.db";
  FillDatabase(path, 40);
  const std::string whole = ReadText(path);
  REQUIRE(whole.size() % 4096 == 0);
  for (const int change : {-1, -2, -3, -4, -5, -6, -7, -8, -64, 1, 8}) {
    INFO("size change " << change << " bytes");
    const std::string damaged =
        change < 0 ? whole.substr(0, whole.size() - static_cast<std::size_t>(-change))
                   : whole + std::string(static_cast<std::size_t>(change), '\0');
    WriteText(path, damaged);
    for (const Access access : {Access::kReadWrite, Access::kReadOnly}) {
      std::string message;
      CHECK(OpenFailure(path, access, &message) == Kind::kCorrupt);
      CHECK(message.find(path.string()) != std::string::npos);
      CHECK(message.find("not a whole number of its 4096-byte pages") != std::string::npos);
      CHECK(ReadText(path) == damaged);
    }
    CHECK(dir.Entries() == std::vector<std::string>{"runs.db"});
  }
  WriteText(path, whole);
  CHECK(Open(path, Access::kReadOnly)->LoadHistory("run").episodes.size() == 41);
}

// A writer that dies without closing: trial 1 with `episodes` episodes,
// each its own commit, left in runs.db-wal (no checkpoint ever runs).
void LeaveCommitsInWal(const fs::path& path, int episodes) {
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    try {
      auto* store = Open(path).release();  // never closed
      store->AddTrial("run", MakeTrial(1, Vector({0.25}), episodes));
      for (int i = 0; i < episodes; ++i) {
        store->AddEpisode("run", MakeEpisode(EpisodeSet::kTraining, 1, i, 50 + i));
      }
    } catch (...) {
      ::_exit(1);
    }
    ::_exit(0);
  }
  int status = 0;
  REQUIRE(::waitpid(child, &status, 0) == child);
  REQUIRE(WIFEXITED(status));
  REQUIRE(WEXITSTATUS(status) == 0);
}

TEST_CASE("SqliteTrialStore opens a database whose WAL still holds data", "[adapters][sqlite]") {
  const TempDir dir;
  const fs::path path = dir / "runs.db";
  FillDatabase(path, 2);
  LeaveCommitsInWal(path, 40);
  REQUIRE(fs::file_size(path.string() + "-wal") > 40 * 4096);
  CHECK(fs::file_size(path) % 4096 == 0);
  CHECK(Open(path, Access::kReadOnly)->LoadHistory("run").episodes.size() == 43);
  const auto store = Open(path);
  CHECK(store->LoadHistory("run").trials.size() == 2);
  // And beside another open writer.
  const auto second = Open(path);
  CHECK(second->LoadHistory("run").episodes.size() == 43);
}

TEST_CASE("SqliteTrialStore with create = false (resume) refuses what holds no runs, unchanged",
          "[adapters][sqlite]") {
  const TempDir dir;
  const fs::path path = dir / "runs.db";
  const auto open_existing = [&](std::string* message) -> std::optional<Kind> {
    try {
      OpenSqliteTrialStore({.path = path, .create = false, .clock = &kClock});
      return std::nullopt;
    } catch (const TrialStoreError& e) {
      *message = e.what();
      return e.kind();
    }
  };
  std::string message;
  SECTION("a missing file") {
    CHECK(open_existing(&message) == Kind::kNotFound);
    CHECK(message.find("no such file") != std::string::npos);
    CHECK(dir.Entries().empty());
  }
  SECTION("an empty (0-byte) file") {
    WriteText(path, "");
    CHECK(open_existing(&message) == Kind::kNotFound);
    CHECK(message.find("empty (0 bytes)") != std::string::npos);
    CHECK(fs::file_size(path) == 0);
    CHECK(dir.Entries() == std::vector<std::string>{"runs.db"});
    // A read-write open that may create treats it as a new database, on purpose.
    Open(path)->CreateRun(MakeRun("run"));
    CHECK(open_existing(&message) == std::nullopt);
  }
  SECTION("an SQLite file without bopt-gmm's tables") {
    {
      RawDb raw(path);
      raw.Exec("CREATE TABLE t (x); DROP TABLE t");
    }
    const std::string bytes = ReadText(path);
    CHECK(open_existing(&message) == Kind::kNotFound);
    CHECK(message.find("without bopt-gmm's tables") != std::string::npos);
    CHECK(ReadText(path) == bytes);
    CHECK(dir.Entries() == std::vector<std::string>{"runs.db"});
  }
  if (!message.empty()) {
    INFO(message);
    CHECK(message.find(path.string()) != std::string::npos);
    CHECK(message.find("nothing was changed") != std::string::npos);
  }
}

TEST_CASE("SqliteTrialStore fails fast with kBusy naming an externally held write lock",
          "[adapters][sqlite]") {
  const TempDir dir;
  const fs::path path = dir / "runs.db";
  const auto store = Open(path, Access::kReadWrite, std::chrono::milliseconds(100));
  store->CreateRun(MakeRun("run"));
  auto lock = store->LockRun("run");
  RawDb shell(path);  // as `sqlite3 runs.db` after BEGIN IMMEDIATE
  shell.Exec("BEGIN IMMEDIATE");
  const auto busy_message = [&](const std::function<void()>& call) {
    try {
      call();
    } catch (const TrialStoreError& e) {
      CHECK(e.kind() == Kind::kBusy);
      return std::string(e.what());
    }
    FAIL("no exception");
    return std::string();
  };
  const std::string first =
      busy_message([&] { store->AddTrial("run", MakeTrial(0, Vector({0.5}))); });
  INFO(first);
  CHECK(first.find("storing run 'run' trial 0") != std::string::npos);
  CHECK(first.find("another connection holds the database's write lock") != std::string::npos);
  CHECK(first.find("held for more than the 100 ms this store waits") != std::string::npos);
  CHECK(first.find("sqlite3 shell") != std::string::npos);
  // On the way out (status, lock release) the store does not wait again.
  const std::string second =
      busy_message([&] { store->SetRunStatus("run", RunStatus::kInterrupted, 1.0, "busy"); });
  INFO(second);
  CHECK(second.find("setting the status of run 'run'") != std::string::npos);
  CHECK(second.find("still held (this store gave up waiting for it earlier)") !=
        std::string::npos);
  lock.reset();  // its holder row stays behind (a description only); the kernel lock goes
  CHECK_FALSE(store->IsRunLocked("run"));
  // Opening for writing while the lock is held says the same.
  std::string message;
  CHECK(OpenFailure(path, Access::kReadWrite, &message) == Kind::kBusy);
  CHECK(message.find("another connection holds the database's write lock") != std::string::npos);
  shell.Exec("ROLLBACK");
  // Once it is released, writes go through, and the next wait is a full one again.
  store->AddTrial("run", MakeTrial(0, Vector({0.5})));
  shell.Exec("BEGIN IMMEDIATE");
  CHECK(busy_message([&] { store->AddTrial("run", MakeTrial(1, Vector({0.5}))); })
            .find("held for more than the 100 ms") != std::string::npos);
  shell.Exec("ROLLBACK");
  CHECK(store->LoadHistory("run").trials.size() == 1);
}

TEST_CASE("SqliteTrialStore read-only open beside a WAL in a directory it cannot write "
          "names the directory", "[adapters][sqlite]") {
  const TempDir dir;
  const fs::path sub = dir / "data";
  fs::create_directory(sub);
  const fs::path path = sub / "runs.db";
  FillDatabase(path, 2);
  // A writer that died left its commits in runs.db-wal; SQLite's -shm index
  // is gone (e.g. the files were copied without it).
  LeaveCommitsInWal(path, 1);
  REQUIRE(fs::file_size(path.string() + "-wal") > 0);
  fs::remove(path.string() + "-shm");
  const std::string bytes = ReadText(path);
  fs::permissions(dir.path(), fs::perms::all);
  fs::permissions(path, fs::perms::all);
  fs::permissions(path.string() + "-wal", fs::perms::all);
  fs::permissions(sub, fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                           fs::perms::group_exec | fs::perms::others_read |
                           fs::perms::others_exec);
  const std::optional<int> code = InUnprivilegedChild([&] {
    try {
      OpenSqliteTrialStoreReader(path);
      return 1;
    } catch (const TrialStoreError& e) {
      const std::string message = e.what();
      std::fprintf(stderr, "%s\n", message.c_str());
      if (e.kind() != Kind::kReadOnly) return 10 + static_cast<int>(e.kind());
      if (message.find("its directory " + sub.string() + " is not writable") == std::string::npos) {
        return 4;
      }
      return message.find("runs.db-wal exists") == std::string::npos ? 5 : 0;
    }
  });
  fs::permissions(sub, fs::perms::all);
  if (!code) {
    WARN("cannot drop root privileges here; skipped");
    return;
  }
  CHECK(*code == 0);
  CHECK(ReadText(path) == bytes);
}

TEST_CASE("SqliteTrialStore needs a clock to write and never reads the system time",
          "[adapters][sqlite]") {
  const TempDir dir;
  const fs::path path = dir / "runs.db";
  CHECK_THROWS_AS(OpenSqliteTrialStore({.path = path}), InvalidArgument);
  CHECK_FALSE(fs::exists(path));
  testing::FakeClock clock;
  clock.utc = "2030-06-07T08:09:10Z";
  const auto store = OpenSqliteTrialStore({.path = path, .clock = &clock});
  store->CreateRun(MakeRun("run"));
  const auto lock = store->LockRun("run");
  store->SetRunStatus("run", RunStatus::kInterrupted, 2.0, "");
  RawDb raw(path);
  CHECK(raw.Int("SELECT count(*) FROM schema_version WHERE applied_utc = '2030-06-07T08:09:10Z'") ==
        3);
  CHECK(raw.Int("SELECT count(*) FROM run_holders WHERE since_utc = '2030-06-07T08:09:10Z'") == 1);
  CHECK(raw.Int("SELECT count(*) FROM runs WHERE updated_utc = '2030-06-07T08:09:10Z'") == 1);
  // Readers need none.
  CHECK(OpenSqliteTrialStoreReader(path)->FindRun("run")->updated_utc == "2030-06-07T08:09:10Z");
}

TEST_CASE("SqliteTrialStore stores episode reasons as the same text as before",
          "[adapters][sqlite]") {
  // Files written before the reason became an enum hold these words; they
  // must read back, and new files must hold the same words.
  const TempDir dir;
  const fs::path path = dir / "runs.db";
  const auto store = Open(path);
  store->CreateRun(MakeRun("run"));
  store->AddTrial("run", MakeTrial(0, Vector({0.5}), 4));
  const EpisodeStatus reasons[] = {EpisodeStatus::kSuccess, EpisodeStatus::kHorizon,
                                   EpisodeStatus::kLeftWorkspace, EpisodeStatus::kSimulationError};
  for (int i = 0; i < 4; ++i) {
    EpisodeRecord episode = MakeEpisode(EpisodeSet::kTraining, 0, i, 1);
    episode.reason = reasons[i];
    store->AddEpisode("run", episode);
  }
  RawDb raw(path);
  CHECK(raw.Int("SELECT count(*) FROM episodes WHERE (idx = 0 AND reason = 'success') OR "
                "(idx = 1 AND reason = 'horizon') OR (idx = 2 AND reason = 'left_workspace') OR "
                "(idx = 3 AND reason = 'simulation_error')") == 4);
  raw.Exec("UPDATE episodes SET reason = 'running' WHERE idx = 3");
  try {
    store->LoadHistory("run");
    FAIL("no exception");
  } catch (const TrialStoreError& e) {
    CHECK(e.kind() == Kind::kCorrupt);
    CHECK(std::string(e.what()).find("training 0 episode 3: unknown episode end reason 'running'") !=
          std::string::npos);
  }
}

}  // namespace
}  // namespace boptgmm

namespace boptgmm {
namespace {

TEST_CASE("SqliteTrialStore run lock is shared by every spelling of the path",
          "[adapters][sqlite]") {
  const TempDir dir;
  const fs::path path = dir / "runs.db";
  fs::create_directories(dir / "sub");
  fs::create_symlink(path, dir / "link.db");
  const auto first = Open(path);
  first->CreateRun(MakeRun("run"));
  const auto lock = first->LockRun("run");
  for (const fs::path& other : {dir / "link.db", dir / "sub" / ".." / "runs.db"}) {
    INFO(other);
    const auto second = Open(other);
    CHECK(second->IsRunLocked("run"));
    CHECK_THROWS_AS(second->LockRun("run"), TrialStoreError);
  }
}

TEST_CASE("SqliteTrialStore: processes creating one new database at once all succeed",
          "[adapters][sqlite]") {
  for (int round = 0; round < 5; ++round) {
    const TempDir dir;
    const fs::path path = dir / "runs.db";
    std::vector<pid_t> children;
    for (int child = 0; child < 4; ++child) {
      const pid_t pid = ::fork();
      if (pid == 0) {
        int code = 0;
        try {
          const auto store = Open(path);
          store->CreateRun(MakeRun("run-" + std::to_string(child)));
        } catch (const std::exception& e) {
          std::fprintf(stderr, "child %d: %s\n", child, e.what());
          code = 1;
        }
        ::_exit(code);
      }
      children.push_back(pid);
    }
    int failures = 0;
    for (const pid_t pid : children) {
      int status = 0;
      ::waitpid(pid, &status, 0);
      if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) ++failures;
    }
    INFO("round " << round);
    CHECK(failures == 0);
    CHECK(Open(path, Access::kReadOnly)->ListRuns().size() == 4);
  }
}

}  // namespace
}  // namespace boptgmm
