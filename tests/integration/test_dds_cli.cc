// bopt-gmm optimize --robot dds against real bopt-gmm-simbot processes on
// loopback, each test on its own DDS domain (90-119): the stored history
// equals the in-process run bit for bit (one cell and two), a real-time
// robot gives a close result, kills of the optimiser or of the robot lose
// nothing and count nothing twice, and a missing, misnamed, stale, NaN or
// faulted robot gives a clear error or an aborted episode, never a counted
// failure. Every process is killed when its test ends.

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "adapters/dds_test_robot.h"
#include "boptgmm/adapters/mujoco/mujoco_tasks.h"
#include "integration/dds_processes.h"

namespace boptgmm::testing {
namespace {

using Catch::Matchers::Contains;

// A short run with a new incumbent (seed 1: two deep evaluations).
const std::vector<std::string> kRun = {"optimize",          "--task",        "drawer",
                                       "--episodes",        "120",           "--eval-episodes",
                                       "4",                 "--deep-eval-episodes", "12",
                                       "--seed",            "1",             "--run",
                                       "r"};

std::vector<std::string> Join(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// The in-process run of kRun into `db`.
std::vector<std::string> InProcessHistory(const TempDir& dir, const std::string& db) {
  std::string log;
  REQUIRE(RunBoptGmm(dir, Join(kRun, {"--db", db, "--threads", "2"}), 300, &log) == 0);
  return StoredHistory(dir / db);
}

// Writes p.json in `dir`: a drawer policy of `components` components fitted
// to `count` recorded demonstrations (in-process).
void WritePolicyFile(const TempDir& dir, int count, int components) {
  std::string log;
  REQUIRE(RunBoptGmm(dir, {"demos", "--task", "drawer", "--count", std::to_string(count), "--seed",
                           "1", "--out", "d.csv"},
                     120, &log) == 0);
  REQUIRE(RunBoptGmm(dir, {"fit", "--demos", "d.csv", "--components", std::to_string(components),
                           "--out", "p.json"},
                     120, &log) == 0);
}

std::int64_t CountRows(const std::filesystem::path& db, const std::string& table) {
  if (!std::filesystem::exists(db)) return 0;
  const std::vector<std::string> rows = StoredRows(db, "SELECT count(*) FROM " + table);
  return rows.empty() ? 0 : std::stoll(rows.front());
}

// The counted episodes in a database another process is writing; -1 while
// it cannot tell (no file or tables yet, a write in progress).
std::int64_t EpisodesSoFar(const std::filesystem::path& db) {
  sqlite3* connection = nullptr;
  std::int64_t count = -1;
  if (sqlite3_open_v2(db.c_str(), &connection, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_stmt* statement = nullptr;
    if (sqlite3_prepare_v2(connection, "SELECT count(*) FROM episodes", -1, &statement,
                           nullptr) == SQLITE_OK &&
        sqlite3_step(statement) == SQLITE_ROW) {
      count = sqlite3_column_int64(statement, 0);
    }
    sqlite3_finalize(statement);
  }
  sqlite3_close(connection);
  return count;
}

// Waits (up to 120 s) until `db`, written by `writer`, holds at least
// `count` counted episodes.
void AwaitEpisodes(const std::filesystem::path& db, std::int64_t count, ChildProcess& writer) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (std::chrono::steady_clock::now() < until) {
    if (EpisodesSoFar(db) >= count) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  FAIL("fewer than " << count << " episodes stored in " << db << " after 120 s; its writer "
       << (writer.running() ? "still runs" : "has ended") << " and says:\n" << writer.log());
}

TEST_CASE("optimize --robot dds against lock-step simbots stores the in-process run bit for bit",
          "[integration][dds]") {
  TempDir dir;
  const std::vector<std::string> expected = InProcessHistory(dir, "mujoco.db");
  REQUIRE(CountRows(dir / "mujoco.db", "episodes") == 120 + 2 * 12);
  SECTION("one cell") {
    ChildProcess simbot(SimbotArgs(90, "cell1"), dir / "simbot.log");
    std::string log;
    REQUIRE(RunBoptGmm(dir, Join(Join(kRun, {"--db", "one.db"}), DdsFlags(90, "cell1")), 300,
                       &log) == 0);
    INFO(log);
    CheckSameHistory(StoredHistory(dir / "one.db"), expected);
    CHECK(CountRows(dir / "one.db", "aborted_episodes") == 0);
  }
  SECTION("two cells") {
    ChildProcess a(SimbotArgs(91, "lab/a"), dir / "a.log");
    ChildProcess b(SimbotArgs(91, "lab/b"), dir / "b.log");
    std::string log;
    REQUIRE(RunBoptGmm(dir, Join(Join(kRun, {"--db", "two.db"}), DdsFlags(91, "lab/a,lab/b")),
                       300, &log) == 0);
    INFO(log);
    CheckSameHistory(StoredHistory(dir / "two.db"), expected);
    // Both cells ran episodes (the simbot's summary: "stopped after N
    // episodes, M steps").
    REQUIRE(a.Terminate() == 0);
    REQUIRE(b.Terminate() == 0);
    for (const std::string& summary : {a.log(), b.log()}) {
      INFO(summary);
      const std::size_t at = summary.find("stopped after ");
      REQUIRE(at != std::string::npos);
      CHECK(std::stoi(summary.substr(at + 14)) >= 20);
    }
  }
}

TEST_CASE("evaluate --robot dds on a lock-step simbot prints the in-process result",
          "[integration][dds]") {
  TempDir dir;
  std::string log;
  WritePolicyFile(dir, 8, 4);
  const std::vector<std::string> evaluate = {"evaluate", "--task", "drawer", "--policy", "p.json",
                                             "--episodes", "16", "--seed", "3", "--format",
                                             "json"};
  std::string in_process;
  REQUIRE(RunBoptGmm(dir, Join(evaluate, {"--threads", "2"}), 300, &in_process) == 0);
  ChildProcess a(SimbotArgs(101, "a"), dir / "a.log");
  ChildProcess b(SimbotArgs(101, "b"), dir / "b.log");
  std::vector<std::string> flags = DdsFlags(101, "a,b");
  flags.resize(flags.size() - 2);  // evaluate has no operator, so no --on-fault
  std::string on_robots;
  REQUIRE(RunBoptGmm(dir, Join(evaluate, flags), 300, &on_robots) == 0);
  CHECK(on_robots == in_process);
  CHECK_THAT(in_process, Contains("\"episodes\":16"));
}

TEST_CASE("a real-time simbot gives a result close to the in-process run", "[integration][dds]") {
  // In real time the robot steps on its own clock with the newest command;
  // a command that arrives after the robot's tick is applied one period
  // late, so trajectories differ from the lock-step ones by a little, and a
  // borderline episode may end the other way. The same base policy (from a
  // file) is deep-evaluated on the same 12 held-out seeds by both runs.
  TempDir dir;
  std::string log;
  WritePolicyFile(dir, 10, 5);
  const std::vector<std::string> short_run = {
      "optimize", "--task", "drawer", "--policy", "p.json", "--episodes", "4",
      "--eval-episodes", "4", "--deep-eval-episodes", "12", "--seed", "1", "--run", "r"};
  REQUIRE(RunBoptGmm(dir, Join(short_run, {"--db", "mujoco.db", "--threads", "1"}), 300, &log) ==
          0);
  // Robot time runs 5x the wall clock: 150 steps/s, a period of 6.7 ms and a
  // watchdog of 40 ms wall time (enough headroom on a loaded machine).
  ChildProcess simbot(SimbotArgs(92, "rt", {"--mode", "real-time", "--time-scale", "5"}),
                      dir / "simbot.log");
  REQUIRE(RunBoptGmm(dir, Join(Join(short_run, {"--db", "rt.db"}), DdsFlags(92, "rt")), 300,
                     &log) == 0);
  const std::string base = "SELECT successes FROM evaluations WHERE number = 0";
  const int in_process = std::stoi(StoredRows(dir / "mujoco.db", base).front());
  const int real_time = std::stoi(StoredRows(dir / "rt.db", base).front());
  const std::string steps =
      "SELECT avg(steps) FROM episodes WHERE episode_set = 'evaluation' AND owner = 0";
  const double in_process_steps = std::stod(StoredRows(dir / "mujoco.db", steps).front());
  const double real_time_steps = std::stod(StoredRows(dir / "rt.db", steps).front());
  INFO("base policy successes of 12: in-process " << in_process << ", real-time " << real_time
                                                   << "; mean steps " << in_process_steps
                                                   << " and " << real_time_steps);
  CHECK(std::abs(in_process - real_time) <= 3);
  CHECK(std::abs(in_process_steps - real_time_steps) <= 0.15 * in_process_steps);
  WARN("real-time simbot at 5x: base policy " << real_time << "/12 vs in-process " << in_process
                                              << "/12; mean steps " << real_time_steps << " vs "
                                              << in_process_steps);
}

// An in-test subscriber to one robot's ee_pose and episode_state.
class RobotWatcher {
 public:
  RobotWatcher(int domain, const std::string& name_space)
      : participant_(domain, dds::LoopbackConfig()),
        pose_topic_(participant_, geometry_msgs_msg_dds__PoseStamped__desc,
                    dds::TopicName(name_space, "ee_pose"), dds::StateQos()),
        state_topic_(participant_, boptgmm_msgs_msg_dds__EpisodeState__desc,
                     dds::TopicName(name_space, "episode_state"), dds::StateQos()),
        pose_(participant_, pose_topic_, dds::StateQos()),
        state_(participant_, state_topic_, dds::StateQos()) {}

  // The newest pose within `seconds`, false when none came.
  bool NextPose(double seconds, Eigen::Vector3d* p) {
    dds::OwnedSample<geometry_msgs_msg_dds__PoseStamped_> sample(
        geometry_msgs_msg_dds__PoseStamped__desc);
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < until) {
      if (pose_.Take(&sample.value()) == 1) {
        const auto& q = sample.value().pose.position;
        *p = Eigen::Vector3d(q.x, q.y, q.z);
        return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }

  // Waits up to `seconds` for a running episode's state at a step in
  // [low, high].
  bool AwaitRunningStep(std::uint32_t low, std::uint32_t high, double seconds) {
    dds::OwnedSample<boptgmm_msgs_msg_dds__EpisodeState_> sample(
        boptgmm_msgs_msg_dds__EpisodeState__desc);
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < until) {
      if (state_.Take(&sample.value()) == 1 && sample.value().status == 0 &&
          sample.value().step >= low && sample.value().step <= high) {
        return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return false;
  }

  // Waits up to `seconds` for an episode_state with `status`; its message.
  bool AwaitStatus(int status, double seconds, std::string* message) {
    dds::OwnedSample<boptgmm_msgs_msg_dds__EpisodeState_> sample(
        boptgmm_msgs_msg_dds__EpisodeState__desc);
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < until) {
      if (state_.Take(&sample.value()) == 1 && sample.value().status == status) {
        *message = sample.value().message;
        return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }

 private:
  dds::Participant participant_;
  dds::Topic pose_topic_;
  dds::Topic state_topic_;
  dds::Reader pose_;
  dds::Reader state_;
};

// The robot still publishes ee_pose, and it does not change over 0.5 s.
void CheckFingerStill(RobotWatcher& watcher) {
  Eigen::Vector3d before = Eigen::Vector3d::Zero();
  Eigen::Vector3d after = Eigen::Vector3d::Ones();
  REQUIRE(watcher.NextPose(5.0, &before));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  REQUIRE(watcher.NextPose(5.0, &after));
  CHECK(before == after);
}

TEST_CASE("kill -9 of the optimiser: the simbot stops the finger and resume continues bit-identically",
          "[integration][dds]") {
  TempDir dir;
  const std::vector<std::string> expected = InProcessHistory(dir, "mujoco.db");
  SECTION("lock-step: the robot ends the episode as 'controller lost' and resume is exact") {
    ChildProcess simbot(SimbotArgs(93, "cell"), dir / "simbot.log");
    RobotWatcher watcher(93, "cell");
    {
      ChildProcess optimiser(
          Join(Join(Join({kBoptGmmBinary}, kRun), {"--db", "killed.db"}), DdsFlags(93, "cell")),
          dir / "optimiser.log", dir.path());
      AwaitEpisodes(dir / "killed.db", 30, optimiser);
      // Mid-episode: a step well before any episode's end.
      REQUIRE(watcher.AwaitRunningStep(20, 300, 60.0));
      optimiser.Kill();  // SIGKILL: no goodbye on DDS
    }
    // The heartbeat's liveliness lease (1 s) expires; the robot ends the
    // episode it was in and holds still.
    std::string message;
    REQUIRE(watcher.AwaitStatus(5, 15.0, &message));
    CHECK(message == "controller lost: its heartbeat's liveliness expired");
    CheckFingerStill(watcher);
    std::string log;
    REQUIRE(RunBoptGmm(dir, Join({"resume", "--run", "r", "--db", "killed.db"},
                                 DdsFlags(93, "cell")),
                       300, &log) == 0);
    INFO(log);
    CheckSameHistory(StoredHistory(dir / "killed.db"), expected);
  }
  SECTION("real time: the robot's watchdog stops the finger") {
    ChildProcess simbot(SimbotArgs(94, "cell", {"--mode", "real-time", "--time-scale", "5"}),
                        dir / "simbot.log");
    RobotWatcher watcher(94, "cell");
    ChildProcess optimiser(
        Join(Join(Join({kBoptGmmBinary}, kRun), {"--db", "rt.db"}), DdsFlags(94, "cell")),
        dir / "optimiser.log", dir.path());
    AwaitEpisodes(dir / "rt.db", 10, optimiser);
    optimiser.Kill();
    // The robot keeps publishing; within its watchdog (0.2 s robot time)
    // plus the heartbeat lease the finger stands still.
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    CheckFingerStill(watcher);
  }
}

TEST_CASE("kill -9 of the lock-step simbot at random moments: aborted attempts and an exact history",
          "[integration][dds]") {
  TempDir dir;
  const std::vector<std::string> expected = InProcessHistory(dir, "mujoco.db");
  auto simbot = std::make_unique<ChildProcess>(SimbotArgs(100, "cell"), dir / "simbot.log");
  ChildProcess optimiser(
      Join(Join(Join({kBoptGmmBinary}, kRun), {"--db", "killed.db"}), DdsFlags(100, "cell")),
      dir / "optimiser.log", dir.path());
  // After the base policy exists (its demonstrations are recorded on the
  // robot too, and an aborted recording attempt would change them).
  AwaitEpisodes(dir / "killed.db", 1, optimiser);
  std::mt19937 rng(20261218);
  std::uniform_int_distribution<int> pause_ms(200, 1500);
  int kills = 0;
  for (int k = 0; k < 10 && optimiser.running(); ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(pause_ms(rng)));
    simbot->Kill();
    ++kills;
    simbot = std::make_unique<ChildProcess>(SimbotArgs(100, "cell"),
                                            dir / ("simbot" + std::to_string(k) + ".log"));
  }
  const int code = optimiser.Wait(300);
  INFO(optimiser.log());
  REQUIRE(code == 0);
  CheckSameHistory(StoredHistory(dir / "killed.db"), expected);
  const std::int64_t aborted = CountRows(dir / "killed.db", "aborted_episodes");
  INFO(kills << " kills, " << aborted << " aborted attempts stored");
  CHECK(kills >= 3);
  CHECK(aborted >= 1);
  CHECK(aborted <= kills);
  for (const std::string& message :
       StoredRows(dir / "killed.db", "SELECT message FROM aborted_episodes")) {
    CHECK_THAT(message, Contains("lost robot cell") || Contains("stale state: robot cell"));
  }
}

TEST_CASE("a robot that never appears or answers under another namespace is a clear one-line error",
          "[integration][dds]") {
  TempDir dir;
  std::string log;
  const std::vector<std::string> flags = DdsFlags(95, "cell1", "5", "1");
  const int none = RunBoptGmm(dir, Join(Join(kRun, {"--db", "none.db"}), flags), 120, &log);
  CHECK(none == 1);
  CHECK(CountLines(log) == 1);
  CHECK_THAT(log, Contains("bopt-gmm optimize: error: no robot answered on DDS domain 95 at "
                           "rt/cell1/robot_status (type boptgmm_msgs::msg::dds_::RobotStatus_) "
                           "within 1 s"));
  ChildProcess simbot(SimbotArgs(95, "cell2"), dir / "simbot.log");
  const int wrong = RunBoptGmm(dir, Join(Join(kRun, {"--db", "wrong.db"}), flags), 120, &log);
  CHECK(wrong == 1);
  CHECK(CountLines(log) == 1);
  CHECK_THAT(log, Contains("under the namespace(s) cell2: check --robots (this run looks for "
                           "'cell1')"));
  CHECK(CountRows(dir / "wrong.db", "episodes") == 0);
}

TEST_CASE("robot flags: usage errors name the flag and config-file keys work like flags",
          "[integration][dds]") {
  TempDir dir;
  const auto usage = [&](const std::vector<std::string>& args, const std::string& part) {
    std::string log;
    const int code = RunBoptGmm(dir, Join(kRun, args), 60, &log);
    INFO(log);
    CHECK(code == 2);
    CHECK(CountLines(log) == 1);
    CHECK_THAT(log, Contains(part));
  };
  usage({"--robots", "a"}, "--robots needs --robot dds");
  usage({"--robot", "ros"}, "--robot must be mujoco or dds, got 'ros'");
  usage({"--robot", "dds", "--robots", "a,/a"}, "--robots: robot namespace '/a' is given twice");
  usage({"--robot", "dds", "--robots", "cell-1"}, "--robots: invalid robot namespace 'cell-1'");
  usage({"--robot", "dds", "--state-timeout", "0.01"},
        "--state-timeout: state_timeout 0.01 s is below one control period");
  usage({"--robot", "dds", "--dds-domain", "300"}, "--dds-domain: domain_id must be in [0, 232]");
  usage({"--robot", "dds", "--reset-timeout", "-1"}, "--reset-timeout must be in (0, 1e6] seconds");
  usage({"--robot", "dds", "--on-fault", "pray"}, "--on-fault:");
  // The same settings from a config file.
  std::ofstream(dir / "robot.cfg") << "robot = dds\nrobots = nobody\ndds-domain = 102\n"
                                      "robot-timeout = 1\n";
  std::string log;
  CHECK(RunBoptGmm(dir, Join(kRun, {"--config", "robot.cfg", "--db", "cfg.db"}), 60, &log) == 1);
  CHECK_THAT(log, Contains("no robot answered on DDS domain 102 at rt/nobody/robot_status"));
  // The graph names the DDS environment in place of MuJoCo's.
  REQUIRE(RunBoptGmm(dir, {"graph", "--robot", "dds"}, 60, &log) == 0);
  CHECK_THAT(log, Contains("environment:dds"));
  CHECK_THAT(log, Contains("cell-operator:terminal"));
  CHECK_THAT(log, !Contains("environment:mujoco"));
}

TEST_CASE("a stale stream aborts the episode which is run again: the history stays exact",
          "[integration][dds]") {
  TempDir dir;
  const std::vector<std::string> expected = InProcessHistory(dir, "mujoco.db");
  // 2 s without state, once, after 20000 control steps (inside the run).
  ChildProcess simbot(SimbotArgs(96, "cell", {"--fault", "drop-state:after=20000,ms=2000"}),
                      dir / "simbot.log");
  const std::vector<std::string> flags = DdsFlags(96, "cell", "0.5");
  std::string log;
  REQUIRE(RunBoptGmm(dir, Join(Join(kRun, {"--db", "stale.db"}), flags), 300, &log) == 0);
  INFO(log);
  CheckSameHistory(StoredHistory(dir / "stale.db"), expected);
  const std::vector<std::string> aborted =
      StoredRows(dir / "stale.db", "SELECT message FROM aborted_episodes");
  REQUIRE(aborted.size() == 1);
  CHECK_THAT(aborted[0], Contains("stale state: robot cell sent no complete state for 0.5 s"));
}

TEST_CASE("a second optimiser on a cell that one drives already is refused, naming the first",
          "[integration][dds]") {
  TempDir dir;
  ChildProcess simbot(SimbotArgs(102, "cell"), dir / "simbot.log");
  ChildProcess first(
      Join(Join(Join({kBoptGmmBinary}, kRun), {"--db", "first.db"}), DdsFlags(102, "cell")),
      dir / "first.log", dir.path());
  AwaitEpisodes(dir / "first.db", 5, first);
  std::string log;
  const int code = RunBoptGmm(
      dir, Join(Join(kRun, {"--db", "second.db"}), DdsFlags(102, "cell")), 120, &log);
  INFO(log);
  CHECK(code == 1);
  CHECK_THAT(log, Contains("another controller ('bopt-gmm pid "));
  CHECK_THAT(log, Contains("is driving robot cell on DDS domain 102"));
  CHECK_THAT(log, Contains("two controllers must never command one arm"));
  // The second stored nothing it ran: no episode of its own reached the robot.
  CHECK(CountRows(dir / "second.db", "episodes") == 0);
}

TEST_CASE("a fault status aborts the episode and stops the run with the robot's fault text",
          "[integration][dds]") {
  TempDir dir;
  ChildProcess simbot(
      SimbotArgs(97, "cell", {"--fault", "fault-status:after=30000,message=joint 4 overheated"}),
      dir / "simbot.log");
  std::string log;
  const int code = RunBoptGmm(dir, Join(Join(kRun, {"--db", "fault.db"}), DdsFlags(97, "cell")),
                              300, &log);
  INFO(log);
  // The attempt is aborted and stored apart; each retry finds the robot
  // still faulted (Configure refuses it: one more attempt, nothing stored),
  // until --on-fault retry gives up: the run stops, resumable.
  CHECK(code == 130);
  CHECK_THAT(log, Contains("reports a fault: joint 4 overheated"));
  CHECK_THAT(log, Contains("running it again (retry 5 of 5)"));
  CHECK_THAT(log, Contains("aborted 6 times in a row, stopping the run"));
  CHECK_THAT(log, Contains("bopt-gmm resume"));
  const std::vector<std::string> aborted =
      StoredRows(dir / "fault.db", "SELECT message FROM aborted_episodes");
  REQUIRE(aborted.size() == 1);
  CHECK_THAT(aborted[0], Contains("joint 4 overheated"));
  // Never a counted failure.
  CHECK(CountRows(dir / "fault.db", "episodes WHERE reason = 'aborted'") == 0);
}

TEST_CASE("NaN in a state sample aborts that attempt: the episode is run again and counts once",
          "[integration][dds]") {
  TempDir dir;
  std::string log;
  // A base policy from a file: the in-test robot is a point mass, on which
  // the drawer's scripted demonstrator would not succeed.
  WritePolicyFile(dir, 6, 3);
  TestRobotOptions options;
  options.domain_id = 98;
  options.robot_namespace = "peer";
  options.horizon = 600;
  options.success_threshold = DefaultTaskParameters("drawer").success_threshold;
  options.nan_at_step = 7;
  options.nan_episodes = 1;
  TestRobot robot(options);
  const std::vector<std::string> run = {"optimize", "--task", "drawer", "--policy", "p.json",
                                        "--episodes", "8", "--eval-episodes", "4",
                                        "--deep-eval-episodes", "4", "--run", "nan",
                                        "--db", "nan.db"};
  REQUIRE(RunBoptGmm(dir, Join(run, DdsFlags(98, "peer")), 300, &log) == 0);
  INFO(log);
  const std::vector<std::string> aborted =
      StoredRows(dir / "nan.db", "SELECT seed, message FROM aborted_episodes");
  REQUIRE(aborted.size() == 1);
  CHECK_THAT(aborted[0], Contains("robot peer sent a non-finite ee_pose.pose.position at step 7"));
  // Every episode counted once, none as aborted, the aborted one's seed among them.
  CHECK(CountRows(dir / "nan.db", "episodes") == 8 + 4);
  CHECK(CountRows(dir / "nan.db", "episodes WHERE reason = 'aborted'") == 0);
  const std::string seed = aborted[0].substr(0, aborted[0].find('|'));
  CHECK(CountRows(dir / "nan.db", "episodes WHERE seed = '" + seed + "'") == 1);
}

// The rehearsal of a sensed run on a real cell: the success sensor judges
// the episodes and halts one as soon as it sees the threshold passed, then
// the next episode's reset comes while the robot (run past success, as a
// real cell cannot tell success itself) still counts the old one as
// running. Against lock-step simbots this is the in-process sensed run.
std::int64_t StepsOfSimbot(ChildProcess& simbot) {
  REQUIRE(simbot.Terminate() == 0);
  const std::string summary = simbot.log();
  INFO(summary);
  const std::size_t at = summary.find(" episodes, ");
  REQUIRE(at != std::string::npos);
  return std::stoll(summary.substr(at + 11));
}

// The one-line JSON that bopt-gmm printed into `log`, wall-time fields
// left out.
nlohmann::json PrintedJson(const std::string& log, const std::string& first_key) {
  const std::size_t at = log.find("{\"" + first_key + "\":");
  REQUIRE(at != std::string::npos);
  nlohmann::json json = nlohmann::json::parse(log.substr(at, log.find('\n', at) - at));
  for (const char* key : {"wall_seconds", "call_seconds", "optimizer_seconds"}) json.erase(key);
  return json;
}

TEST_CASE("a sensed run over DDS: halts by the sensor, then resets mid-episode, give the in-process "
          "run", "[integration][dds][sensing]") {
  TempDir dir;
  std::string log;
  REQUIRE(RunBoptGmm(dir, {"demos", "--task", "drawer", "--count", "8", "--seed", "1", "--out",
                           "d.csv"},
                     120, &log) == 0);
  const std::vector<std::string> run = {
      "optimize",   "--task", "drawer",         "--demos", "d.csv", "--episodes", "8",
      "--eval-episodes", "4", "--deep-eval-episodes", "2", "--seed", "2", "--sensor",
      "apriltag-sim", "--format", "json", "--run", "r"};
  REQUIRE(RunBoptGmm(dir, Join(run, {"--db", "mujoco.db", "--threads", "2"}), 300, &log) == 0);
  const nlohmann::json in_process = PrintedJson(log, "run");
  ChildProcess a(SimbotArgs(110, "lab/a", {"--run-past-success"}), dir / "a.log");
  ChildProcess b(SimbotArgs(110, "lab/b", {"--run-past-success"}), dir / "b.log");
  REQUIRE(RunBoptGmm(dir, Join(Join(run, {"--db", "dds.db"}), DdsFlags(110, "lab/a,lab/b")), 300,
                     &log) == 0);
  INFO(log);
  CHECK(PrintedJson(log, "run").dump() == in_process.dump());
  CheckSameHistory(StoredHistory(dir / "dds.db"), StoredHistory(dir / "mujoco.db"));
  const std::string verdicts =
      "SELECT episode_set, owner, idx, seed, reason, steps, final_progress, measured_progress "
      "FROM episodes ORDER BY episode_set, owner, idx";
  const std::vector<std::string> expected = StoredRows(dir / "mujoco.db", verdicts);
  CHECK(StoredRows(dir / "dds.db", verdicts) == expected);
  CHECK(expected.size() == 8 + 2);  // training and the base policy's deep evaluation
  CHECK(CountRows(dir / "dds.db", "aborted_episodes") == 0);
  // No reset was refused or retried: a refused attempt stores nothing and
  // a retry on a fresh connection would hide it from the numbers.
  CHECK_THAT(log, !Contains("refused") && !Contains("running it again"));
  // The sensor stopped episodes before the horizon (each such stop is a
  // Halt followed by a reset mid-episode on the robot) ...
  const std::int64_t halted = CountRows(
      dir / "dds.db", "episodes WHERE reason = 'success' AND steps < " +
                          std::to_string(MujocoControllerParameters{}.horizon));
  INFO(halted << " episodes halted by the sensor");
  CHECK(halted >= 4);
  // ... and a halted lock-step robot holds still: the robots stepped
  // exactly the steps stored, none for a Halt.
  const std::int64_t stored_steps =
      std::stoll(StoredRows(dir / "dds.db", "SELECT sum(steps) FROM episodes").front());
  CHECK(StepsOfSimbot(a) + StepsOfSimbot(b) == stored_steps);
}

TEST_CASE("evaluate --robot dds --sensor apriltag-sim on a robot run past success agrees with its "
          "joint", "[integration][dds][sensing]") {
  TempDir dir;
  std::string log;
  WritePolicyFile(dir, 10, 5);
  const std::vector<std::string> evaluate = {"evaluate", "--task", "drawer", "--policy", "p.json",
                                             "--episodes", "4", "--seed", "3", "--sensor",
                                             "apriltag-sim", "--format", "json"};
  REQUIRE(RunBoptGmm(dir, Join(evaluate, {"--threads", "1"}), 300, &log) == 0);
  const nlohmann::json in_process = PrintedJson(log, "task");
  ChildProcess simbot(SimbotArgs(111, "cell", {"--run-past-success"}), dir / "simbot.log");
  std::vector<std::string> flags = DdsFlags(111, "cell");
  flags.resize(flags.size() - 2);  // evaluate has no operator, so no --on-fault
  REQUIRE(RunBoptGmm(dir, Join(evaluate, flags), 300, &log) == 0);
  INFO(log);
  const nlohmann::json on_robot = PrintedJson(log, "task");
  CHECK(on_robot.dump() == in_process.dump());
  const nlohmann::json& sensor = on_robot.at("sensor");
  CHECK(sensor.at("name") == "apriltag-sim");
  // Successes, each stopped by the sensor mid-episode on the robot.
  CHECK(on_robot.at("successes").get<int>() >= 2);
  CHECK(sensor.at("judged") == 4);
  CHECK(sensor.at("agree_with_joint") == 4);
  CHECK(sensor.at("abs_error_max").get<double>() < 0.003);
}

}  // namespace
}  // namespace boptgmm::testing
