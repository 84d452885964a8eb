// The Environment over DDS (optimiser side of docs/robots.md) against a
// scripted robot in this process (dds_test_robot.h; its own domain id per
// test case, Cyclone on loopback only): episodes with exact numbers,
// Configure's errors (no robot, wrong namespace, wrong parameters, wrong
// type), and every way an episode is aborted (NaN, fault, stale stream,
// status 5, robot gone, Halt from another thread) with zero velocity sent.

#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <thread>

#include <catch2/catch.hpp>

#include "adapters/dds_test_robot.h"
#include "boptgmm/adapters/dds/dds_robot.h"
#include "dds_entities.h"
#include "support/allocation_counter.h"

namespace boptgmm {
namespace {

using testing::TestRobot;
using testing::TestRobotOptions;
using Catch::Matchers::Contains;

constexpr double kPeriod = 1.0 / 30.0;

DdsRobotConfig ConfigFor(int domain, const std::string& name_space) {
  DdsRobotConfig config;
  config.domain_id = domain;
  config.namespaces = {name_space};
  config.cyclone_config = dds::LoopbackConfig();
  config.robot_timeout = std::chrono::duration<double>(5.0);
  config.state_timeout = std::chrono::duration<double>(2.0);  // a loaded machine
  config.reset_timeout = std::chrono::duration<double>(5.0);
  config.expected = {.name = "drawer",
                     .horizon = 40,
                     .control_period = std::chrono::duration<double>(1.0 / 30.0),
                     .success_threshold = 0.1,
                     .progress_unit = "m"};
  return config;
}

TestRobotOptions RobotOn(int domain, const std::string& name_space) {
  TestRobotOptions options;
  options.domain_id = domain;
  options.robot_namespace = name_space;
  return options;
}

std::string ConfigureError(const DdsRobotConfig& config) {
  const auto factory = MakeDdsEnvironmentFactory(config);
  try {
    factory->Create();
  } catch (const DdsRobotError& error) {
    return error.what();
  }
  return "(no error)";
}

TEST_CASE("DDS episodes: observations are the robot's samples and time is step × period",
          "[adapters][dds]") {
  TestRobot robot(RobotOn(60, "cell1"));
  const auto factory = MakeDdsEnvironmentFactory(ConfigFor(60, "cell1"));
  CHECK(factory->cells() == 1);
  CHECK(factory->CellName(0) == "robot cell1");
  CHECK(factory->CellName(3) == "robot cell1");
  CHECK(factory->info().halt_on_stop);
  CHECK(factory->info().simulation_substeps == 0);
  CHECK_FALSE(factory->info().scene_reset_by_operator);
  const auto environment = factory->Create();
  CHECK(environment->state() == EnvironmentState::kActive);

  for (const std::uint64_t seed : {3u, 11u}) {
    const Observation first = environment->Reset(seed);
    double x = 0.0, y = 0.0, z = 0.0;
    TestRobot::StartOf(seed, &x, &y, &z);
    CHECK(first.time.count() == 0.0);
    CHECK(first.p_object_ee == Eigen::Vector3d(x, y, z));
    CHECK(first.p_world_ee == Eigen::Vector3d(x + 1.0, y, z));
    CHECK(first.object_joint == x);
    // The robot moves the finger by v · period exactly, so the numbers below
    // are the robot's own arithmetic.
    const Eigen::Vector3d v(0.05, -0.01, 0.002);
    StepResult result;
    int k = 0;
    do {
      result = environment->Step(v);
      ++k;
      x += v.x() * kPeriod;
      y += v.y() * kPeriod;
      z += v.z() * kPeriod;
      INFO("seed " << seed << " step " << k);
      REQUIRE(result.observation.p_object_ee == Eigen::Vector3d(x, y, z));
      CHECK(result.observation.time.count() == k * kPeriod);
      CHECK(result.observation.f_world_wrist == Eigen::Vector3d(0.0, 0.0, -0.5 * k));
      CHECK(result.observation.object_joint_velocity == v.x());
    } while (result.status == EpisodeStatus::kRunning && k < 100);
    // x reaches the 0.1 m threshold: 0.1 / (0.05 / 30) = 60 steps would, but
    // the horizon of 40 comes first for seed 3 (start 0.003) and 11 (0.004).
    CHECK(result.status == EpisodeStatus::kHorizon);
    CHECK(k == 40);
    CHECK(environment->FailureMessage().empty());
  }
  // A fast finger succeeds, and the status comes from the robot.
  environment->Reset(1);
  StepResult result;
  int k = 0;
  do {
    result = environment->Step(Eigen::Vector3d(0.3, 0.0, 0.0));
    ++k;
  } while (result.status == EpisodeStatus::kRunning && k < 100);
  CHECK(result.status == EpisodeStatus::kSuccess);
  CHECK(k == 10);  // 0.001 + 10 · 0.01 >= 0.1
  CHECK(robot.steps_taken() == 40 + 40 + 10);
}

TEST_CASE("DDS Configure: a robot that never appears names domain and topic and type and timeout",
          "[adapters][dds]") {
  DdsRobotConfig config = ConfigFor(61, "cell1");
  config.robot_timeout = std::chrono::duration<double>(0.5);
  const std::string message = ConfigureError(config);
  CHECK_THAT(message, Contains("no robot answered on DDS domain 61 at rt/cell1/robot_status "
                               "(type boptgmm_msgs::msg::dds_::RobotStatus_) within 0.5 s"));
  CHECK_THAT(message, Contains("--dds-domain"));
}

TEST_CASE("DDS Configure: a wrong namespace names the namespaces that do answer",
          "[adapters][dds]") {
  TestRobot robot(RobotOn(62, "lab/cell2"));
  DdsRobotConfig config = ConfigFor(62, "cell1");
  config.robot_timeout = std::chrono::duration<double>(1.0);
  const std::string message = ConfigureError(config);
  CHECK_THAT(message, Contains("no robot answered on DDS domain 62 at rt/cell1/robot_status"));
  CHECK_THAT(message, Contains("under the namespace(s) lab/cell2: check --robots"));
}

TEST_CASE("DDS Configure: a robot with other parameters is refused naming both values",
          "[adapters][dds]") {
  struct Case {
    const char* what;
    void (*change)(TestRobotOptions&);
    const char* expected;
  };
  const Case cases[] = {
      {"task", [](TestRobotOptions& o) { o.task = "hatch"; },
       "serves task 'hatch', this run needs 'drawer'"},
      {"horizon", [](TestRobotOptions& o) { o.horizon = 600; },
       "has a horizon of 600 steps, this run needs 40"},
      {"rate", [](TestRobotOptions& o) { o.control_rate_hz = 10.0; },
       "runs at 10 Hz, this run needs 30 Hz"},
      {"threshold", [](TestRobotOptions& o) { o.success_threshold = 0.15; },
       "has success threshold 0.14999999999999999, this run needs 0.10000000000000001"},
      {"unit", [](TestRobotOptions& o) { o.progress_unit = "rad"; },
       "measures progress in 'rad', this run in 'm'"},
      {"protocol", [](TestRobotOptions& o) { o.protocol_version = 2; },
       "speaks protocol version 2, this optimiser version 1"},
  };
  int domain = 63;
  for (const Case& c : cases) {
    INFO(c.what);
    TestRobotOptions options = RobotOn(domain, "cell1");
    c.change(options);
    TestRobot robot(options);
    const std::string message = ConfigureError(ConfigFor(domain, "cell1"));
    CHECK_THAT(message, Contains("robot at rt/cell1/robot_status (DDS domain " +
                                 std::to_string(domain) + ")"));
    CHECK_THAT(message, Contains(c.expected));
    ++domain;
  }
}

TEST_CASE("DDS Configure: a robot_status of another type is a type mismatch naming both",
          "[adapters][dds]") {
  TestRobotOptions options = RobotOn(69, "cell1");
  options.status_of_wrong_type = true;
  TestRobot robot(options);
  DdsRobotConfig config = ConfigFor(69, "cell1");
  config.robot_timeout = std::chrono::duration<double>(3.0);
  const std::string message = ConfigureError(config);
  CHECK_THAT(message, Contains("type mismatch on DDS domain 69 at rt/cell1/robot_status"));
  CHECK_THAT(message, Contains("'boptgmm_msgs::msg::dds_::Heartbeat_'"));
  CHECK_THAT(message, Contains("'boptgmm_msgs::msg::dds_::RobotStatus_'"));
}

// The robot's newest command once a zero one arrived, or after 5 s (the
// zero twist travels on its own; no timing is asserted).
double NewestCommandX(const TestRobot& robot) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (robot.last_command_x() != 0.0 && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return robot.last_command_x();
}

// Runs an episode of a constant command until it ends (at most 100 steps).
StepResult RunOut(Environment& environment, std::uint64_t seed, int* steps) {
  environment.Reset(seed);
  StepResult result;
  *steps = 0;
  do {
    result = environment.Step(Eigen::Vector3d(0.02, 0.0, 0.0));
    ++*steps;
  } while (result.status == EpisodeStatus::kRunning && *steps < 100);
  return result;
}

TEST_CASE("DDS episodes are aborted with a message saying why and zero velocity sent",
          "[adapters][dds]") {
  struct Case {
    const char* what;
    void (*change)(TestRobotOptions&);
    int steps;
    const char* expected;
  };
  const Case cases[] = {
      {"NaN", [](TestRobotOptions& o) { o.nan_at_step = 5; }, 5,
       "robot cell1 sent a non-finite ee_pose.pose.position at step 5"},
      {"fault", [](TestRobotOptions& o) { o.fault_at_step = 3; }, 4,
       "robot cell1 reports a fault: gripper jammed"},
      {"status 5", [](TestRobotOptions& o) { o.abort_at_step = 7; }, 7,
       "robot cell1 aborted the episode: controller lost"},
      {"stale", [](TestRobotOptions& o) { o.silent_after_step = 4; }, 5,
       "stale state: robot cell1 sent no complete state for 0.3 s after step 4"},
  };
  int domain = 70;
  for (const Case& c : cases) {
    INFO(c.what);
    TestRobotOptions options = RobotOn(domain, "cell1");
    c.change(options);
    TestRobot robot(options);
    DdsRobotConfig config = ConfigFor(domain, "cell1");
    config.state_timeout = std::chrono::duration<double>(0.3);
    const auto environment = MakeDdsEnvironmentFactory(config)->Create();
    int steps = 0;
    const StepResult result = RunOut(*environment, 2, &steps);
    CHECK(result.status == EpisodeStatus::kAborted);
    CHECK_THAT(environment->FailureMessage(), Contains(c.expected));
    // The fault is seen when the robot reports it, at the latest on the
    // next step's wait; the others end exactly where planted.
    if (std::string(c.what) == "fault") {
      CHECK(steps >= 3);
      CHECK(steps <= 4);
    } else {
      CHECK(steps == c.steps);
    }
    // Halt's zero twist reached the robot.
    CHECK(NewestCommandX(robot) == 0.0);
    ++domain;
  }
}

TEST_CASE("DDS: time this side spends before a command does not count against the robot",
          "[adapters][dds]") {
  // A lock-step robot steps only on a command: a success sensor taking its
  // reference frames after the reset, or rendering a sample between steps,
  // delays the command past the state timeout without the robot being late.
  TestRobotOptions options = RobotOn(64, "cell1");
  TestRobot robot(options);
  DdsRobotConfig config = ConfigFor(64, "cell1");
  config.state_timeout = std::chrono::duration<double>(0.15);
  const auto environment = MakeDdsEnvironmentFactory(config)->Create();
  environment->Reset(5);
  for (int step = 0; step < 3; ++step) {
    std::this_thread::sleep_for(std::chrono::milliseconds(400));
    const StepResult result = environment->Step(Eigen::Vector3d(0.01, 0.0, 0.0));
    INFO("step " << step << ": " << environment->FailureMessage());
    CHECK(result.status == EpisodeStatus::kRunning);
  }
}

TEST_CASE("DDS: a refused reset throws with the robot's reason", "[adapters][dds]") {
  TestRobotOptions options = RobotOn(74, "cell1");
  options.refuse_resets = true;
  TestRobot robot(options);
  const auto environment = MakeDdsEnvironmentFactory(ConfigFor(74, "cell1"))->Create();
  CHECK_THROWS_WITH(environment->Reset(8),
                    Contains("robot cell1 refused the reset for episode seed 8: e-stop pressed"));
}

TEST_CASE("DDS: Halt from another thread wakes a Step blocked on a silent robot",
          "[adapters][dds]") {
  TestRobotOptions options = RobotOn(75, "cell1");
  options.silent_after_step = 2;
  TestRobot robot(options);
  DdsRobotConfig config = ConfigFor(75, "cell1");
  // Without the guard condition the Step below would wait this long and
  // then report a stale state, not a halt.
  config.state_timeout = std::chrono::duration<double>(60.0);
  const auto environment = MakeDdsEnvironmentFactory(config)->Create();
  environment->Reset(4);
  CHECK(environment->Step(Eigen::Vector3d(0.02, 0.0, 0.0)).status == EpisodeStatus::kRunning);
  CHECK(environment->Step(Eigen::Vector3d(0.02, 0.0, 0.0)).status == EpisodeStatus::kRunning);
  std::thread halter([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    environment->Halt();
  });
  const StepResult result = environment->Step(Eigen::Vector3d(0.02, 0.0, 0.0));
  halter.join();
  CHECK(result.status == EpisodeStatus::kAborted);
  CHECK_THAT(environment->FailureMessage(),
             Contains("halted: Environment::Halt (a stop request or a watchdog) while waiting "
                      "for robot cell1's state after step 2"));
  CHECK(NewestCommandX(robot) == 0.0);
  // The next episode runs normally.
  environment->Reset(4);
  CHECK(environment->Step(Eigen::Vector3d(0.02, 0.0, 0.0)).status == EpisodeStatus::kRunning);
}

TEST_CASE("DDS: a robot that goes away mid-episode aborts it as lost; Reset waits for it to return",
          "[adapters][dds]") {
  auto robot = std::make_unique<TestRobot>(RobotOn(76, "cell1"));
  DdsRobotConfig config = ConfigFor(76, "cell1");
  config.state_timeout = std::chrono::duration<double>(30.0);  // liveliness must tell first
  const auto environment = MakeDdsEnvironmentFactory(config)->Create();
  environment->Reset(5);
  CHECK(environment->Step(Eigen::Vector3d(0.02, 0.0, 0.0)).status == EpisodeStatus::kRunning);
  // A command the robot will never answer: its participant is deleted
  // while the Step waits.
  std::thread remover([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    robot.reset();
  });
  const StepResult result = environment->Step(Eigen::Vector3d(0.02, 0.0, 0.0));
  remover.join();
  if (result.status == EpisodeStatus::kRunning) {
    // The robot answered before it went; the next step waits.
    CHECK(environment->Step(Eigen::Vector3d(0.02, 0.0, 0.0)).status == EpisodeStatus::kAborted);
  } else {
    CHECK(result.status == EpisodeStatus::kAborted);
  }
  CHECK_THAT(environment->FailureMessage(),
             Contains("lost robot cell1: its robot_status writer on rt/cell1/robot_status is no "
                      "longer alive"));
  // Reset waits for the robot to come back (here: it does not).
  CHECK_THROWS_WITH(environment->Reset(6),
                    Contains("no robot answered on DDS domain 76 at rt/cell1/robot_status"));
  // A robot that comes back is used again by the same environment, and the
  // episode is the seed's.
  robot = std::make_unique<TestRobot>(RobotOn(76, "cell1"));
  const Observation first = environment->Reset(6);
  double x = 0.0, y = 0.0, z = 0.0;
  TestRobot::StartOf(6, &x, &y, &z);
  CHECK(first.p_object_ee == Eigen::Vector3d(x, y, z));
  CHECK(environment->Step(Eigen::Vector3d(0.02, 0.0, 0.0)).status == EpisodeStatus::kRunning);
  CHECK(robot->steps_taken() == 1);
}

TEST_CASE("DDS: an environment made after another one resets the robot for its own seed",
          "[adapters][dds]") {
  // The robot answers a request id it answered last with that old reply: a
  // new environment (the runner makes one after every aborted episode) must
  // not reuse its predecessor's ids.
  TestRobot robot(RobotOn(79, "cell1"));
  const auto factory = MakeDdsEnvironmentFactory(ConfigFor(79, "cell1"));
  factory->Create()->Reset(3);
  const Observation first = factory->Create()->Reset(4);
  double x = 0.0, y = 0.0, z = 0.0;
  TestRobot::StartOf(4, &x, &y, &z);
  CHECK(first.p_object_ee == Eigen::Vector3d(x, y, z));
  CHECK(robot.resets() == 2);
}

TEST_CASE("DDS: several cells with one environment each run at once", "[adapters][dds]") {
  TestRobot a(RobotOn(77, "a"));
  TestRobot b(RobotOn(77, "b"));
  DdsRobotConfig config = ConfigFor(77, "a");
  config.namespaces = {"a", "b"};
  const auto factory = MakeDdsEnvironmentFactory(config);
  CHECK(factory->cells() == 2);
  CHECK(factory->CellName(1) == "robot b");
  CHECK(factory->CellName(2) == "robot a");
  int steps[2] = {0, 0};
  StepResult results[2];
  std::thread cells[2];
  for (int cell = 0; cell < 2; ++cell) {
    cells[cell] = std::thread([&, cell] {
      const auto environment = factory->Create(cell);
      results[cell] = RunOut(*environment, 9, &steps[cell]);
    });
  }
  for (std::thread& t : cells) t.join();
  CHECK(results[0].status == EpisodeStatus::kHorizon);
  CHECK(steps[0] == 40);
  CHECK(steps[1] == 40);
  CHECK(results[0].observation.p_object_ee == results[1].observation.p_object_ee);
  CHECK(a.steps_taken() == 40);
  CHECK(b.steps_taken() == 40);
}

TEST_CASE("DDS Step: the client's own code allocates nothing per step", "[adapters][dds]") {
  TestRobotOptions options = RobotOn(78, "cell1");
  options.horizon = 400;
  options.success_threshold = 1e9;
  TestRobot robot(options);
  DdsRobotConfig config = ConfigFor(78, "cell1");
  config.expected.horizon = 400;
  config.expected.success_threshold = 1e9;
  const auto environment = MakeDdsEnvironmentFactory(config)->Create();
  environment->Reset(1);
  for (int k = 0; k < 20; ++k) environment->Step(Eigen::Vector3d(0.001, 0.0, 0.0));  // warm up
  constexpr int kSteps = 300;
  std::int64_t allocations = 0;
  {
    testing::ScopedAllocationCount count;
    for (int k = 0; k < kSteps; ++k) {
      const StepResult result = environment->Step(Eigen::Vector3d(0.001, 0.0, 0.0));
      testing::KeepAlive(&result);
    }
    count.Stop();
    allocations = count.count();
  }
  // Counted on every thread of the process: the robot's writes and Cyclone's
  // receive thread included. What Cyclone does per step is reported, not
  // asserted (docs/robots_optimizer.md states the figure).
  WARN("allocations per step in the whole process: " << static_cast<double>(allocations) / kSteps);
  CHECK(robot.steps_taken() == 20 + kSteps);
}

TEST_CASE("DdsRobotConfig::IsValid names the field and its value", "[adapters][dds]") {
  DdsRobotConfig config = ConfigFor(0, "cell1");
  std::string error;
  CHECK(config.IsValid(&error));
  const auto refused = [](DdsRobotConfig c) {
    std::string why;
    CHECK_FALSE(c.IsValid(&why));
    return why;
  };
  DdsRobotConfig c = config;
  c.domain_id = 233;
  CHECK(refused(c) == "domain_id must be in [0, 232], got 233");
  c = config;
  c.namespaces = {};
  CHECK(refused(c) == "namespaces is empty: give one per robot cell");
  c.namespaces = {"cell-1"};
  CHECK_THAT(refused(c), Contains("invalid robot namespace 'cell-1'"));
  c.namespaces = {"cell1", "/cell1"};
  CHECK(refused(c) == "robot namespace '/cell1' is given twice");
  c = config;
  c.topics.wrench = "ee_pose";
  CHECK(refused(c) == "topics.wrench 'ee_pose' names another topic too");
  c = config;
  c.topics.cmd_twist = "9cmd";
  CHECK(refused(c) == "topics.cmd_twist '9cmd' is not a ROS 2 name");
  c = config;
  c.state_timeout = std::chrono::duration<double>(0.01);
  CHECK_THAT(refused(c), Contains("state_timeout 0.01 s is below one control period"));
  c = config;
  c.reset_timeout = std::chrono::duration<double>(std::numeric_limits<double>::infinity());
  CHECK(refused(c) == "reset_timeout must be in (0, 1e6] s, got inf");
  c = config;
  c.expected.horizon = 0;
  CHECK(refused(c) == "expected: horizon must be >= 1 step, got 0");
  CHECK_THROWS_AS(MakeDdsEnvironmentFactory(c), InvalidArgument);
}

}  // namespace
}  // namespace boptgmm
