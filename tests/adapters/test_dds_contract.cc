// The Environment contract (tests/contracts/environment_contract.h) against
// the Environment over DDS: the optimiser side (MakeDdsEnvironmentFactory)
// connected on loopback to the robot side (ServeEnvironmentOverDds) serving a
// MuJoCo task in lock-step on a thread of this process, as bopt-gmm-simbot
// does. Each TEST_CASE has its own DDS domain id (130-139).

#include <atomic>
#include <chrono>
#include <exception>
#include <memory>
#include <string>
#include <thread>

#include <catch2/catch.hpp>

#include "boptgmm/adapters/dds/dds_robot.h"
#include "boptgmm/adapters/dds/dds_robot_server.h"
#include "boptgmm/adapters/mujoco/mujoco_tasks.h"
#include "contracts/environment_contract.h"
#include "adapters/flag_stop.h"
#include "dds_entities.h"

namespace boptgmm {
namespace {

using testing::FlagStop;

// A lock-step robot serving MuJoCo `task` on `domain`, namespace "contract",
// on its own thread from construction (once its topics exist) to destruction.
class ServedTask {
 public:
  ServedTask(const std::string& task, int domain) {
    MujocoEnvironmentConfig simulation;
    simulation.task = DefaultTaskParameters(task);
    simulation_ = MakeMujocoEnvironmentFactory(simulation);
    environment_ = simulation_->Create();
    server_.domain_id = domain;
    server_.robot_namespace = "contract";
    server_.mode = DdsRobotMode::kLockStep;
    server_.dds_config = dds::LoopbackConfig();
    thread_ = std::thread([this] {
      try {
        ServeEnvironmentOverDds(server_, *environment_, stop_, [this] { ready_ = true; });
      } catch (...) {
        error_ = std::current_exception();
        ready_ = true;
      }
    });
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (!ready_ && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (error_) {
      stop_.Request();
      thread_.join();
      std::rethrow_exception(error_);
    }
  }
  ~ServedTask() {
    stop_.Request();
    thread_.join();
  }
  ServedTask(const ServedTask&) = delete;
  ServedTask& operator=(const ServedTask&) = delete;

  // The optimiser side's configuration for this robot.
  DdsRobotConfig ClientConfig() const {
    DdsRobotConfig config;
    config.domain_id = server_.domain_id;
    config.namespaces = {server_.robot_namespace};
    config.cyclone_config = server_.dds_config;
    config.robot_timeout = std::chrono::duration<double>(10.0);
    // Lock-step: only a stalled machine makes a state late; none of the
    // contract's promises is about staleness.
    config.state_timeout = std::chrono::duration<double>(5.0);
    config.reset_timeout = std::chrono::duration<double>(10.0);
    config.expected = simulation_->info();
    return config;
  }

 private:
  std::unique_ptr<EnvironmentFactory> simulation_;
  std::unique_ptr<Environment> environment_;
  DdsRobotServerConfig server_;
  FlagStop stop_;
  std::atomic<bool> ready_{false};
  std::exception_ptr error_;
  std::thread thread_;
};

// What differs from a simulation: one robot cell, and a process in which
// Cyclone's threads (and here the served robot's) allocate while Step runs.
// Measured on the drawer: 256-260 allocations in its 603 steps (0.43 per
// step), all from other threads (the served robot and Cyclone's receive and
// heartbeat paths; with the robot in its own process bopt-gmm-bench dds counts
// 0.04 per step, docs/performance.md). A bound of one per step holds that with
// room for a loaded machine and still fails for a Step that allocates once
// per call (a planted `new` in DoStep gave 855 > 603).
testing::EnvironmentContractOptions RobotOptions() {
  return {.whole_process_allocations_are_ours = false,
          .max_allocations_per_step = 1.0,
          .concurrent_environments = false};
}

// One TEST_CASE per task: the contract's SECTIONs must not sit in a loop.
TEST_CASE("The drawer over DDS keeps the Environment contract", "[adapters][dds][contract]") {
  const ServedTask robot("drawer", 130);
  testing::CheckEnvironmentContract(*MakeDdsEnvironmentFactory(robot.ClientConfig()),
                                    RobotOptions());
}

TEST_CASE("The hatch over DDS keeps the Environment contract", "[adapters][dds][contract]") {
  const ServedTask robot("hatch", 131);
  testing::CheckEnvironmentContract(*MakeDdsEnvironmentFactory(robot.ClientConfig()),
                                    RobotOptions());
}

TEST_CASE("The door over DDS keeps the Environment contract", "[adapters][dds][contract]") {
  const ServedTask robot("door", 132);
  testing::CheckEnvironmentContract(*MakeDdsEnvironmentFactory(robot.ClientConfig()),
                                    RobotOptions());
}

}  // namespace
}  // namespace boptgmm
