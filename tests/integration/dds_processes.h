#pragma once
// Real processes for the DDS integration suite: a child killed (SIGKILL) and
// reaped when it goes out of scope, whatever the test did; bopt-gmm-simbot
// on loopback; and the rows of a run database with the wall-clock columns
// left out, for bit-for-bit comparisons.

#include <fcntl.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>

#include "adapters/temp_dir.h"
#include "dds_entities.h"
#include "integration/run_cli.h"

namespace boptgmm::testing {

inline const std::string kSimbotBinary = std::string(BOPTGMM_BINARY_DIR) + "/bin/bopt-gmm-simbot";

/// A child process with stdin from /dev/null and stdout + stderr into `log`.
class ChildProcess {
 public:
  ChildProcess(std::vector<std::string> argv, const std::filesystem::path& log,
               const std::filesystem::path& dir = std::filesystem::current_path())
      : log_(log) {
    std::vector<char*> args;
    for (std::string& word : argv) args.push_back(word.data());
    args.push_back(nullptr);
    pid_ = fork();
    REQUIRE(pid_ >= 0);
    if (pid_ == 0) {
      // Dies with the test process, however that ends (a crash, a timeout's
      // kill): no robot may be left serving a domain the next test uses.
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (getppid() == 1) _exit(125);
      const int out = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0666);
      const int null = ::open("/dev/null", O_RDONLY);
      if (out < 0 || null < 0 || chdir(dir.c_str()) != 0) _exit(126);
      dup2(null, STDIN_FILENO);
      dup2(out, STDOUT_FILENO);
      dup2(out, STDERR_FILENO);
      execv(args[0], args.data());
      _exit(127);
    }
  }
  ~ChildProcess() { Kill(); }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  /// SIGKILL now (if still running) and reap.
  void Kill() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGKILL);
    Reap(true);
  }

  /// SIGTERM, then up to 10 s for the exit (then SIGKILL); the exit code.
  int Terminate() {
    if (pid_ > 0) ::kill(pid_, SIGTERM);
    return Wait(10);
  }

  /// Waits up to `seconds` for the exit; the exit code, or -1 when it was
  /// still running (then it is killed) or died of a signal.
  int Wait(int seconds) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
    while (pid_ > 0 && std::chrono::steady_clock::now() < until) {
      if (Reap(false)) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (pid_ > 0) {
      Kill();
      return -1;
    }
    return exit_code_;
  }

  bool running() { return pid_ > 0 && !Reap(false); }
  std::string log() const { return ReadText(log_); }

 private:
  bool Reap(bool block) {
    int status = 0;
    const pid_t got = waitpid(pid_, &status, block ? 0 : WNOHANG);
    if (got != pid_) return false;
    exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    pid_ = -1;
    return true;
  }

  pid_t pid_ = -1;
  int exit_code_ = -1;
  std::filesystem::path log_;
};

/// `bopt-gmm-simbot --task drawer` on loopback.
inline std::vector<std::string> SimbotArgs(int domain, const std::string& name_space,
                                           std::vector<std::string> extra = {}) {
  std::vector<std::string> args = {kSimbotBinary, "--task",       "drawer",
                                   "--dds-domain",    std::to_string(domain),
                                   "--namespace", name_space,     "--dds-config",
                                   dds::LoopbackConfig()};
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

/// Runs bopt-gmm `args` in `dir` to its end (killed after `seconds`); the
/// exit code (-1: killed or signalled), stderr+stdout in *log.
inline int RunBoptGmm(const TempDir& dir, std::vector<std::string> args, int seconds,
                      std::string* log) {
  args.insert(args.begin(), kBoptGmmBinary);
  ChildProcess process(args, dir / ".bopt-gmm.log", dir.path());
  const int code = process.Wait(seconds);
  *log = process.log();
  // Shown with the next assertion, which is usually the one on the code.
  if (code != 0) UNSCOPED_INFO("bopt-gmm exited with " << code << ":\n" << *log);
  return code;
}

/// The DDS flags of bopt-gmm for robots on loopback. The default timeouts
/// are generous: the machine is shared, and a stall is not what most tests
/// are about.
inline std::vector<std::string> DdsFlags(int domain, const std::string& robots,
                                         const std::string& state_timeout = "5",
                                         const std::string& robot_timeout = "30") {
  return {"--robot",         "dds",
          "--robots",        robots,
          "--dds-domain",    std::to_string(domain),
          "--dds-config",    dds::LoopbackConfig(),
          "--state-timeout", state_timeout,
          "--robot-timeout", robot_timeout,
          "--on-fault",      "retry"};
}

/// Every row of the run tables, wall-clock columns (times, durations,
/// timestamps, the lock holder) left out; reals in hex, blobs in hex.
inline std::vector<std::string> StoredRows(const std::filesystem::path& db,
                                           const std::string& table_query) {
  sqlite3* connection = nullptr;
  REQUIRE(sqlite3_open_v2(db.c_str(), &connection, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK);
  sqlite3_stmt* statement = nullptr;
  INFO(table_query);
  REQUIRE(sqlite3_prepare_v2(connection, table_query.c_str(), -1, &statement, nullptr) ==
          SQLITE_OK);
  std::vector<std::string> rows;
  while (sqlite3_step(statement) == SQLITE_ROW) {
    std::string row;
    for (int c = 0; c < sqlite3_column_count(statement); ++c) {
      row += c == 0 ? "" : "|";
      switch (sqlite3_column_type(statement, c)) {
        case SQLITE_NULL:
          row += "NULL";
          break;
        case SQLITE_FLOAT: {
          char text[40];
          std::snprintf(text, sizeof text, "%a", sqlite3_column_double(statement, c));
          row += text;
          break;
        }
        case SQLITE_BLOB: {
          const auto* bytes = static_cast<const unsigned char*>(sqlite3_column_blob(statement, c));
          char hex[3];
          for (int i = 0; i < sqlite3_column_bytes(statement, c); ++i) {
            std::snprintf(hex, sizeof hex, "%02x", bytes[i]);
            row += hex;
          }
          break;
        }
        default:
          row += reinterpret_cast<const char*>(sqlite3_column_text(statement, c));
      }
    }
    rows.push_back(row);
  }
  sqlite3_finalize(statement);
  sqlite3_close(connection);
  return rows;
}

/// The run's stored history: runs, configuration, trials, evaluations and
/// counted episodes (aborted attempts, kept apart, are not part of it).
inline std::vector<std::string> StoredHistory(const std::filesystem::path& db) {
  std::vector<std::string> all;
  for (const char* query :
       {"SELECT name, seed, kind, software_version, status, status_message, policy_components, "
        "policy_state_dim, policy FROM runs ORDER BY id",
        "SELECT run, position, key, value FROM run_config ORDER BY run, position",
        "SELECT * FROM trials ORDER BY run, number",
        "SELECT * FROM evaluations ORDER BY run, number",
        "SELECT run, episode_set, owner, idx, seed, reason, steps, final_progress, message, "
        "positions_rows, positions_cols, positions FROM episodes "
        "ORDER BY run, episode_set, owner, idx"}) {
    const std::vector<std::string> rows = StoredRows(db, query);
    all.push_back(std::string(query) + ": " + std::to_string(rows.size()) + " rows");
    all.insert(all.end(), rows.begin(), rows.end());
  }
  return all;
}

/// Checks that two stored histories are equal, naming the first row that
/// differs (the whole lists are too long to read).
inline void CheckSameHistory(const std::vector<std::string>& actual,
                             const std::vector<std::string>& expected) {
  std::size_t row = 0;
  while (row < actual.size() && row < expected.size() && actual[row] == expected[row]) ++row;
  INFO("rows: " << actual.size() << " stored, " << expected.size() << " expected; first "
                << "difference at row " << row << ":\n  stored:   "
                << (row < actual.size() ? actual[row] : "(none)") << "\n  expected: "
                << (row < expected.size() ? expected[row] : "(none)"));
  CHECK(row == actual.size());
  CHECK(row == expected.size());
}

}  // namespace boptgmm::testing
