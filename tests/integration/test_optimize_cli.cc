// The main job through the real binary: optimise, interrupt, kill -9 at
// random moments, resume, and the refusals that protect stored runs.

#include <signal.h>
#include <grp.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "boptgmm/adapters/sqlite/sqlite_trial_store.h"
#include "boptgmm/domain/random.h"
#include "integration/run_cli.h"
#include "support/run_history_checks.h"

namespace boptgmm::testing {
namespace {

// A short drawer run: 12 trials of 4 episodes, deep evaluations of 8.
const std::string kShortRun =
    "optimize --task drawer --episodes 48 --eval-episodes 4 --deep-eval-episodes 8 "
    "--demo-count 6 --seed 3 --run short";

// Starts bopt-gmm with `args` (split on spaces) in `dir`; stdout and stderr
// go to files there.
pid_t Spawn(const TempDir& dir, const std::string& args, const std::string& log_name) {
  std::vector<std::string> words = {kBoptGmmBinary};
  std::size_t start = 0;
  while (start < args.size()) {
    const std::size_t end = args.find(' ', start);
    const std::string word = args.substr(start, end - start);
    if (!word.empty()) words.push_back(word);
    if (end == std::string::npos) break;
    start = end + 1;
  }
  const std::string log_path = (dir / log_name).string();
  const pid_t pid = fork();
  if (pid == 0) {
    if (chdir(dir.path().c_str()) != 0) _exit(127);
    FILE* log = std::fopen(log_path.c_str(), "w");
    if (log == nullptr) _exit(127);
    dup2(fileno(log), STDOUT_FILENO);
    dup2(fileno(log), STDERR_FILENO);
    std::vector<char*> argv;
    for (std::string& word : words) argv.push_back(word.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

int Wait(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return WIFSIGNALED(status) ? 128 + WTERMSIG(status) : -1;
}

RunHistory Load(const TempDir& dir, const std::string& run) {
  auto store = OpenSqliteTrialStore(
      {.path = dir / "runs.db", .access = SqliteTrialStoreOptions::Access::kReadOnly});
  return store->LoadHistory(run);
}

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST_CASE("optimize stores a run that report-style reads back", "[integration][optimize]") {
  TempDir dir;
  const CliOutcome outcome = RunCli(dir, kShortRun + " --format json");
  INFO(outcome.err);
  REQUIRE(outcome.exit_code == 0);
  const auto json = nlohmann::json::parse(outcome.out);
  CHECK(json["ending"] == "finished");
  CHECK(json["trials"] == 12);
  CHECK(json["training_episodes"] == 48);
  const RunHistory history = Load(dir, "short");
  CHECK(history.run.status == RunStatus::kFinished);
  CHECK(history.trials.size() == 12);
  CHECK(json["base"]["successes"] == history.evaluations[0].successes);
  // The same command again: already finished, exit 0, nothing changes.
  const std::string before = ReadFile(dir / "runs.db");
  const CliOutcome again = RunCli(dir, kShortRun);
  CHECK(again.exit_code == 0);
  CHECK(again.out.find("already finished") != std::string::npos);
  const CliOutcome resumed = RunCli(dir, "resume --run short");
  CHECK(resumed.exit_code == 0);
  CHECK(resumed.out.find("already finished") != std::string::npos);
  CHECK(Load(dir, "short").episodes.size() == history.episodes.size());
  CHECK(ReadFile(dir / "runs.db") == before);
}

// Episodes stored for run "short" in dir/runs.db (-1 without the run).
// A database still being created (empty, no schema yet) counts as no run.
int StoredEpisodes(const TempDir& dir) {
  if (!std::filesystem::exists(dir / "runs.db")) return -1;
  try {
    auto store = OpenSqliteTrialStore(
        {.path = dir / "runs.db", .access = SqliteTrialStoreOptions::Access::kReadOnly});
    if (!store->FindRun("short")) return -1;
    return static_cast<int>(store->LoadHistory("short").episodes.size());
  } catch (const TrialStoreError&) {
    return -1;
  }
}

// Kills `run` (an optimize command for run "short") at `count` random
// moments, resuming each time, and compares the final history with an
// uninterrupted run's. Each process is killed a random 0-40 ms after it has
// stored its first episode (the first one also before that, during start-up),
// so the kills land anywhere in the run — in an episode, a commit, an ask, a
// tell, a refit or a deep evaluation — whatever the machine's speed.
void KillAndResume(const std::string& run, int count, int min_evaluations,
                   const std::string& resume_flags = " --threads 2") {
  TempDir reference_dir;
  REQUIRE(RunCli(reference_dir, run).exit_code == 0);
  const RunHistory reference = Load(reference_dir, "short");
  // Kills must also hit incumbent deep evaluations, so the run needs some.
  REQUIRE(static_cast<int>(reference.evaluations.size()) >= min_evaluations);

  TempDir dir;
  RandomEngine rng(20261214);
  int kills = 0;
  for (int attempt = 0; kills < count && attempt < 10 * count; ++attempt) {
    const int before = StoredEpisodes(dir);
    const pid_t pid =
        Spawn(dir, before < 0 ? run : "resume --run short" + resume_flags, "attempt.log");
    int status = 0;
    bool exited = false;
    for (int poll = 0; poll < 2000 && !exited && StoredEpisodes(dir) <= before; ++poll) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      exited = waitpid(pid, &status, WNOHANG) == pid;
    }
    if (!exited) {
      std::this_thread::sleep_for(std::chrono::milliseconds(UniformIndex(rng, 41)));
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
    }
    INFO(ReadFile(dir / "attempt.log"));
    REQUIRE(((WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) ||
             (WIFEXITED(status) && WEXITSTATUS(status) == 0)));
    if (WIFEXITED(status)) break;  // finished on its own
    ++kills;
  }
  CHECK(kills >= count);
  CHECK(Load(dir, "short").run.status != RunStatus::kFinished);
  const CliOutcome last = RunCli(dir, "resume --run short" + resume_flags);
  INFO(last.err);
  REQUIRE(last.exit_code == 0);
  const RunHistory after = Load(dir, "short");
  RequireSameOutcomes(reference, after);
  CHECK(after.run.status == RunStatus::kFinished);
}

TEST_CASE("kill -9 at 20 random moments loses and repeats nothing",
          "[integration][optimize][reliability]") {
  // Door, seed 4: the incumbent changes twice within the 160 episodes.
  KillAndResume(
      "optimize --task door --episodes 160 --eval-episodes 8 --deep-eval-episodes 8 --seed 4 "
      "--run short --threads 2",
      20, 3);
}

TEST_CASE("kill -9 of the online-GMM baseline loses and repeats nothing",
          "[integration][optimize][reliability]") {
  KillAndResume(
      "optimize --task hatch --baseline online-gmm --episodes 48 --eval-episodes 4 "
      "--online-eval-interval 3 --deep-eval-episodes 8 --demo-count 6 --seed 3 --run short "
      "--threads 2",
      20, 3);
}

TEST_CASE("kill -9 of a run judged by the rendered-scene sensor loses and repeats nothing",
          "[integration][optimize][reliability][sensing]") {
  // Every episode's verdict and measured progress come from the AprilTag
  // sensor on rendered frames; resumed with the same sensor flags, the
  // history is the uninterrupted run's, measured progress bit for bit.
  KillAndResume(
      "optimize --task hatch --episodes 12 --eval-episodes 4 --deep-eval-episodes 2 --seed 2 "
      "--run short --threads 2 --sensor apriltag-sim",
      4, 1, " --threads 2 --sensor apriltag-sim");
}

TEST_CASE("SIGINT's resume command repeats the robot and sensor flags, and continues the run as it ran",
          "[integration][optimize][sensing]") {
  const std::string run =
      "optimize --task hatch --episodes 24 --eval-episodes 4 --deep-eval-episodes 2 --seed 2 "
      "--run short --threads 2 --sensor apriltag-sim --sensor-pixel-noise 3 --synchronous normal";
  // Trial 4's approach hides the moving tag behind the finger for more than
  // 2 s: apriltag-sim waits a blind stretch out (its grace is the episode's
  // length), so the run finishes instead of stopping at that episode.
  TempDir reference_dir;
  const CliOutcome uninterrupted = RunCli(reference_dir, run);
  INFO(uninterrupted.err);
  REQUIRE(uninterrupted.exit_code == 0);
  const RunHistory reference = Load(reference_dir, "short");
  CHECK(reference.aborted.empty());

  TempDir dir;
  const pid_t pid = Spawn(dir, run, "run.log");
  for (int i = 0; i < 6000 && StoredEpisodes(dir) < 6; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  kill(pid, SIGINT);
  const int code = Wait(pid);
  const std::string log = ReadFile(dir / "run.log");
  INFO(log);
  REQUIRE(code == 130);
  REQUIRE(Load(dir, "short").episodes.size() < reference.episodes.size());
  // Every run option that was set, and nothing after it.
  const std::string expected =
      "bopt-gmm resume --db runs.db --run short --threads 2 --synchronous normal --sensor apriltag-sim "
      "--sensor-pixel-noise 3\n";
  REQUIRE(log.find(expected) != std::string::npos);
  // The printed command, run as it is, judges the rest with the same sensor:
  // the history is the uninterrupted run's, measured progress bit for bit.
  const std::string printed = expected.substr(std::string("bopt-gmm ").size());
  const CliOutcome resumed = RunCli(dir, printed.substr(0, printed.size() - 1));
  INFO(resumed.err);
  REQUIRE(resumed.exit_code == 0);
  const RunHistory after = Load(dir, "short");
  RequireSameOutcomes(reference, after);
  for (const EpisodeRecord& episode : after.episodes) CHECK(std::isfinite(episode.measured_progress));
}

TEST_CASE("SIGINT stops after the running episodes and prints the resume command",
          "[integration][optimize]") {
  TempDir dir;
  // Long enough (4000 episodes) that it cannot finish before the signal.
  const pid_t pid = Spawn(dir,
                          "optimize --task drawer --episodes 4000 --eval-episodes 8 "
                          "--deep-eval-episodes 8 --demo-count 6 --seed 3 --run short --threads 1",
                          "run.log");
  for (int i = 0; i < 1000 && StoredEpisodes(dir) < 10; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  kill(pid, SIGINT);
  const int code = Wait(pid);
  const std::string log = ReadFile(dir / "run.log");
  INFO(log);
  CHECK(code == 130);
  CHECK(log.find("bopt-gmm resume --db runs.db --run short") != std::string::npos);
  const RunHistory history = Load(dir, "short");
  CHECK(history.run.status == RunStatus::kInterrupted);
  CHECK(history.run.status_message == "interrupted by a stop request");
  CHECK(history.episodes.size() >= 10);
  CHECK(history.episodes.size() < 4000);
  // The episodes running at the signal were finished and stored: no trial
  // has a gap in its stored episode indices.
  for (const TrialRecord& trial : history.trials) {
    int stored = 0;
    for (const EpisodeRecord& episode : history.episodes) {
      if (episode.set == EpisodeSet::kTraining && episode.owner == trial.number) {
        CHECK(episode.index == stored);
        ++stored;
      }
    }
  }
}

TEST_CASE("SIGTERM stops a run like Ctrl-C, with exit code 143", "[integration][optimize]") {
  TempDir dir;
  const pid_t pid = Spawn(dir,
                          "optimize --task hatch --episodes 4000 --eval-episodes 8 "
                          "--deep-eval-episodes 8 --demo-count 6 --seed 3 --run short --threads 1",
                          "run.log");
  for (int i = 0; i < 1000 && StoredEpisodes(dir) < 10; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  kill(pid, SIGTERM);
  INFO(ReadFile(dir / "run.log"));
  CHECK(Wait(pid) == 143);
  CHECK(Load(dir, "short").run.status == RunStatus::kInterrupted);
}

TEST_CASE("a different configuration under the same name is refused with the difference",
          "[integration][optimize]") {
  TempDir dir;
  REQUIRE(RunCli(dir, kShortRun).exit_code == 0);
  const std::string before = ReadFile(dir / "runs.db");
  const CliOutcome changed = RunCli(
      dir,
      "optimize --task drawer --episodes 48 --eval-episodes 8 --deep-eval-episodes 8 "
      "--demo-count 6 --seed 3 --run short");
  INFO(changed.err);
  CHECK(changed.exit_code == 1);
  CHECK(changed.err.find("eval_episodes: stored '4', requested '8'") != std::string::npos);
  CHECK(ReadFile(dir / "runs.db") == before);
}

TEST_CASE("a second writer of a run is refused while the first runs", "[integration][optimize]") {
  TempDir dir;
  const pid_t first =
      Spawn(dir, "optimize --task drawer --episodes 400 --eval-episodes 8 --demo-count 6 --run long",
            "first.log");
  // Wait until the first process has created the run and started episodes.
  bool running = false;
  for (int i = 0; i < 500 && !running; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    running = std::filesystem::exists(dir / "runs.db") &&
              ReadFile(dir / "first.log").find("base policy") != std::string::npos;
  }
  const CliOutcome second = RunCli(dir, "resume --run long");
  kill(first, SIGKILL);
  Wait(first);
  REQUIRE(running);
  INFO(second.err);
  CHECK(second.exit_code == 1);
  CHECK(second.err.find("pid " + std::to_string(first)) != std::string::npos);
  // After the crash the lock is gone, and the run continues.
  const CliOutcome after = RunCli(dir, "resume --run long --format json");
  CHECK(after.exit_code == 0);
}

TEST_CASE("bad databases are refused before any episode and left unchanged",
          "[integration][optimize]") {
  TempDir dir;
  SECTION("not a database") {
    {
      std::ofstream(dir / "runs.db") << "this is not a database, it is a shopping list\n";
    }
    const std::string before = ReadFile(dir / "runs.db");
    const CliOutcome outcome = RunCli(dir, kShortRun);
    INFO(outcome.err);
    CHECK(outcome.exit_code == 1);
    CHECK(outcome.err.find("runs.db") != std::string::npos);
    CHECK(ReadFile(dir / "runs.db") == before);
  }
  SECTION("resume never creates a database") {
    const CliOutcome outcome = RunCli(dir, "resume --db missing.db --run short");
    CHECK(outcome.exit_code == 1);
    CHECK(outcome.err.find("missing.db: no such database") != std::string::npos);
    CHECK_FALSE(std::filesystem::exists(dir / "missing.db"));
  }
  SECTION("resume of an unknown run names the known ones") {
    REQUIRE(RunCli(dir,
                   "optimize --task drawer --episodes 8 --eval-episodes 4 --deep-eval-episodes 4 "
                   "--demo-count 6 --run short")
                .exit_code == 0);
    const CliOutcome outcome = RunCli(dir, "resume --run nope");
    CHECK(outcome.exit_code == 1);
    CHECK(outcome.err.find("no run named 'nope'") != std::string::npos);
    CHECK(outcome.err.find("short") != std::string::npos);
  }
}

TEST_CASE("a stored incumbent is exported and re-evaluated exactly", "[integration][optimize]") {
  TempDir dir;
  const std::string run =
      "optimize --task drawer --episodes 160 --eval-episodes 8 --deep-eval-episodes 8 "
      "--demo-count 6 --seed 3 --run short";
  const CliOutcome optimized = RunCli(dir, run + " --format json");
  REQUIRE(optimized.exit_code == 0);
  const RunHistory history = Load(dir, "short");
  // The run prints the seed S whose EpisodeSeeds(S, n) are its held-out
  // episodes (DeriveSeed(run seed, 2)): what `evaluate --seed S` runs.
  const std::uint64_t held_out_seed = nlohmann::json::parse(optimized.out)["held_out_seed"];
  CHECK(held_out_seed == DeriveSeed(3, 2));
  const std::string held_out = " --episodes 8 --seed " + std::to_string(held_out_seed);
  for (const EvaluationRecord& evaluation : history.evaluations) {
    INFO("evaluation " << evaluation.number);
    const CliOutcome outcome =
        RunCli(dir, "evaluate --run short --evaluation " + std::to_string(evaluation.number) +
                        held_out + " --format json");
    INFO(outcome.err);
    REQUIRE(outcome.exit_code == 0);
    CHECK(nlohmann::json::parse(outcome.out)["successes"] == evaluation.successes);
  }
  // Export writes the incumbent; evaluating the file gives the same figure.
  const CliOutcome exported = RunCli(dir, "export --run short --out incumbent.json");
  INFO(exported.err);
  REQUIRE(exported.exit_code == 0);
  const CliOutcome file = RunCli(dir, "evaluate --task drawer --policy incumbent.json" + held_out +
                                          " --format json");
  REQUIRE(file.exit_code == 0);
  CHECK(nlohmann::json::parse(file.out)["successes"] == history.evaluations.back().successes);
  const CliOutcome inspected = RunCli(dir, "inspect --policy incumbent.json");
  REQUIRE(inspected.exit_code == 0);
  CHECK(inspected.out.find("fit: none recorded") != std::string::npos);
  CHECK(inspected.out.find("run 'short' evaluation") != std::string::npos);
  CheckFails(RunCli(dir, "export --run short --evaluation 42 --out x.json"), 2, "export",
             "no deep evaluation 42");
  CheckFails(RunCli(dir, "evaluate --run nope"), 1, "evaluate", "no run named 'nope'");
}

// Runs bopt-gmm as uid/gid 65534 when root (root ignores file permissions),
// returning its exit code and stderr. Skips (returns -1) when privileges
// cannot be dropped.
int RunAsNobody(const TempDir& dir, const std::string& args, std::string* err) {
  // The child may write only here, not in `dir`.
  const std::filesystem::path logs = dir / "logs";
  std::filesystem::create_directories(logs);
  std::filesystem::permissions(logs, std::filesystem::perms::all);
  const pid_t pid = fork();
  if (pid == 0) {
    if (geteuid() == 0 &&
        (setgroups(0, nullptr) != 0 || setgid(65534) != 0 || setuid(65534) != 0)) {
      _exit(99);
    }
    const std::string command = "cd '" + dir.path().string() + "' && '" + kBoptGmmBinary + "' " +
                                args + " > /dev/null 2> '" + (logs / "nobody.err").string() + "'";
    const int status = std::system(command.c_str());
    _exit(WIFEXITED(status) ? WEXITSTATUS(status) : 98);
  }
  const int code = Wait(pid);
  if (code == 99) return -1;
  *err = ReadFile(logs / "nobody.err");
  return code;
}

TEST_CASE("a newer schema and a read-only database are refused and left unchanged",
          "[integration][optimize]") {
  TempDir dir;
  REQUIRE(RunCli(dir,
                 "optimize --task drawer --episodes 8 --eval-episodes 4 --deep-eval-episodes 4 "
                 "--demo-count 6 --run short")
              .exit_code == 0);
  SECTION("newer schema") {
    {
      std::fstream file(dir / "runs.db", std::ios::in | std::ios::out | std::ios::binary);
      // The schema version is SQLite's user_version: 4 big-endian bytes at 60.
      file.seekp(60);
      const char version[4] = {0, 0, 0, 9};
      file.write(version, 4);
    }
    const std::string before = ReadFile(dir / "runs.db");
    for (const char* args : {"resume --run short", "runs", "optimize --episodes 8 --run other"}) {
      INFO(args);
      const CliOutcome outcome = RunCli(dir, args);
      CHECK(outcome.exit_code == 1);
      CHECK(outcome.err.find("newer bopt-gmm (schema 9") != std::string::npos);
      CHECK(ReadFile(dir / "runs.db") == before);
    }
  }
  SECTION("read-only file") {
    // Let the unprivileged child into the directory, not at the file.
    std::filesystem::permissions(dir.path(), std::filesystem::perms::owner_all |
                                                 std::filesystem::perms::group_read |
                                                 std::filesystem::perms::group_exec |
                                                 std::filesystem::perms::others_read |
                                                 std::filesystem::perms::others_exec);
    std::filesystem::permissions(dir / "runs.db", std::filesystem::perms::owner_read |
                                                      std::filesystem::perms::group_read |
                                                      std::filesystem::perms::others_read);
    const std::string before = ReadFile(dir / "runs.db");
    std::string err;
    const int code = RunAsNobody(dir, "resume --run short", &err);
    if (code == -1) {
      WARN("cannot drop privileges; read-only case not run");
      return;
    }
    INFO(err);
    CHECK(code == 1);
    CHECK(err.find("runs.db") != std::string::npos);
    CHECK(err.find("read-only") != std::string::npos);
    CHECK(ReadFile(dir / "runs.db") == before);
    // Reading still works: the report needs no write access.
    CHECK(RunAsNobody(dir, "runs", &err) == 0);
  }
}

TEST_CASE("graph prints the component graph in DOT", "[integration][optimize]") {
  TempDir dir;
  const CliOutcome outcome = RunCli(dir, "graph");
  REQUIRE(outcome.exit_code == 0);
  for (const char* node : {"trial-store:sqlite", "environment:mujoco", "optimize", "base-policy",
                           "signal-handler", "progress", "thread-pool", "clock", "logger"}) {
    CHECK(outcome.out.find(node) != std::string::npos);
  }
  CHECK(outcome.out.find("digraph") != std::string::npos);
}

TEST_CASE("the base policy is what fit makes of the same demonstrations, bit for bit",
          "[integration][optimize]") {
  // optimize records the task's demonstrations and fits them with the fit
  // use-case; `demos` + `fit` with the same seeds must give the same GMM.
  TempDir dir;
  REQUIRE(RunCli(dir, "demos --task door --count 7 --seed 5 --out d.csv").exit_code == 0);
  REQUIRE(RunCli(dir, "fit --demos d.csv --components 4 --n-init 2 --reg-covar 1e-5 --seed 9 "
                      "--out fit.json").exit_code == 0);
  const CliOutcome run = RunCli(
      dir, "optimize --task door --demo-count 7 --demo-seed 5 --components 4 --n-init 2 "
           "--reg-covar 1e-5 --fit-seed 9 --episodes 4 --eval-episodes 4 --deep-eval-episodes 2 "
           "--run base");
  INFO(run.err);
  REQUIRE(run.exit_code == 0);
  REQUIRE(RunCli(dir, "export --run base --evaluation 0 --out base.json").exit_code == 0);
  const nlohmann::json fitted = nlohmann::json::parse(ReadFile(dir / "fit.json"));
  const nlohmann::json base = nlohmann::json::parse(ReadFile(dir / "base.json"));
  for (const char* key : {"weights", "means", "covariances"}) {
    INFO(key);
    CHECK(fitted.at(key) == base.at(key));
  }
}

}  // namespace
}  // namespace boptgmm::testing
