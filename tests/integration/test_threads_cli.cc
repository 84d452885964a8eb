// Worker threads through the real binary: an absurd --threads is refused at
// once, and a system that refuses threads (a process limit, as in containers
// and cluster jobs) gives a one-line error and a quick exit, not a hang.

#include <fcntl.h>
#include <grp.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "boptgmm/infrastructure/thread_pool.h"
#include "integration/run_cli.h"

namespace boptgmm::testing {
namespace {

// Exit codes of the child before it becomes bopt-gmm.
constexpr int kCannotDrop = 120;  // could not lower the limit or the user
constexpr int kCannotExec = 121;  // the binary is out of the child's reach

struct BoundedOutcome {
  int exit_code = -1;  // -1 when killed by a signal
  int signal = 0;      // SIGALRM: still running when time was up
  std::string err;
};

// Runs bopt-gmm `args` in `dir` with no stdin and stdout discarded; SIGALRM
// kills it after `seconds`, so a hang fails the test instead of stalling the
// suite. With nproc_limit > 0 the child first lowers RLIMIT_NPROC and, as
// root (whom the limit does not bind), becomes uid/gid 65534.
BoundedOutcome RunBounded(const TempDir& dir, const std::vector<std::string>& args, int seconds,
                          rlim_t nproc_limit = 0) {
  const std::string err_path = (dir / ".stderr").string();
  std::vector<std::string> words = {kBoptGmmBinary};
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& word : words) argv.push_back(word.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    const int err = open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0666);
    const int null = open("/dev/null", O_RDWR);
    if (err < 0 || null < 0 || chdir(dir.path().c_str()) != 0) _exit(kCannotExec);
    dup2(null, STDIN_FILENO);
    dup2(null, STDOUT_FILENO);
    dup2(err, STDERR_FILENO);
    if (nproc_limit > 0) {
      const rlimit limit{.rlim_cur = nproc_limit, .rlim_max = nproc_limit};
      if (setrlimit(RLIMIT_NPROC, &limit) != 0) _exit(kCannotDrop);
      if (geteuid() == 0 &&
          (setgroups(0, nullptr) != 0 || setgid(65534) != 0 || setuid(65534) != 0)) {
        _exit(kCannotDrop);
      }
    }
    alarm(static_cast<unsigned>(seconds));  // survives execv
    execv(argv[0], argv.data());
    _exit(kCannotExec);
  }
  int status = 0;
  REQUIRE(waitpid(pid, &status, 0) == pid);
  BoundedOutcome outcome;
  if (WIFEXITED(status)) outcome.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) outcome.signal = WTERMSIG(status);
  outcome.err = ReadText(err_path);
  std::filesystem::remove(err_path);
  return outcome;
}

void CheckOneErrorLine(const BoundedOutcome& outcome, int code, const std::string& command) {
  INFO("stderr: " << outcome.err);
  REQUIRE(outcome.signal != SIGALRM);
  CHECK(outcome.signal == 0);
  CHECK(outcome.exit_code == code);
  CHECK(CountLines(outcome.err) == 1);
  CHECK(outcome.err.rfind("bopt-gmm " + command + ": error: ", 0) == 0);
}

TEST_CASE("A --threads above the documented maximum is refused before anything starts",
          "[integration][threads]") {
  TempDir dir;
  const std::string limit = std::to_string(MaxThreadPoolWorkers());
  const BoundedOutcome optimize = RunBounded(
      dir, {"optimize", "--threads", "100000", "--episodes", "8", "--run", "absurd"}, 60);
  CheckOneErrorLine(optimize, 2, "optimize");
  CHECK_THAT(optimize.err, Catch::Contains("--threads must be in [0, " + limit + "]"));
  CHECK_THAT(optimize.err, Catch::Contains("got 100000"));
  CHECK_FALSE(std::filesystem::exists(dir / "runs.db"));

  const BoundedOutcome evaluate = RunBounded(
      dir, {"evaluate", "--task", "drawer", "--policy", "p.json", "--threads", "100000"}, 60);
  CheckOneErrorLine(evaluate, 2, "evaluate");
  CHECK_THAT(evaluate.err, Catch::Contains("--threads must be in [0, " + limit + "]"));

  const BoundedOutcome negative =
      RunBounded(dir, {"optimize", "--threads", "-1", "--episodes", "8"}, 60);
  CheckOneErrorLine(negative, 2, "optimize");
  CHECK_THAT(negative.err, Catch::Contains("got -1"));
}

TEST_CASE("Under a process limit optimize exits at once with the system's reason",
          "[integration][threads]") {
  TempDir dir;
  // The unprivileged child writes runs.db and its stderr here.
  std::filesystem::permissions(dir.path(), std::filesystem::perms::all);
  // 200 is within the maximum, so the pool asks the system for 199 threads;
  // 60 processes and threads per user (`ulimit -u 60`) cannot hold them.
  const BoundedOutcome outcome =
      RunBounded(dir,
                 {"optimize", "--threads", "200", "--episodes", "8", "--eval-episodes", "4",
                  "--deep-eval-episodes", "8", "--demo-count", "6", "--run", "limited"},
                 120, 60);
  if (outcome.exit_code == kCannotDrop || outcome.exit_code == kCannotExec) {
    WARN("cannot run bopt-gmm under RLIMIT_NPROC as an unprivileged user here (exit "
         << outcome.exit_code << "); process-limit case not run");
    return;
  }
  CheckOneErrorLine(outcome, 1, "optimize");
  CHECK_THAT(outcome.err, Catch::Contains("refused to start worker thread"));
  CHECK_THAT(outcome.err,
             Catch::Contains("of the 199 asked for (200 workers including the calling thread)"));
  CHECK_THAT(outcome.err, Catch::Contains(std::strerror(EAGAIN)));
}

}  // namespace
}  // namespace boptgmm::testing
