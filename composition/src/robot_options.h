#pragma once
// Which robot runs the episodes (--robot mujoco|dds) and how to reach robots
// over DDS: the flags (and so config-file keys) of optimize, resume and
// evaluate, and the environment factory they choose. The choice is a run
// option, like --threads: it is not stored with the run, so a run started
// in-process can be resumed on a simulated or real robot and vice versa.

#include <memory>
#include <string>

#include "boptgmm/adapters/dds/dds_robot.h"
#include "boptgmm/adapters/mujoco/mujoco_tasks.h"
#include "boptgmm/application/ports/environment.h"
#include "boptgmm/infrastructure/terminal_operator.h"
#include "cli.h"

namespace boptgmm::cli {

/// The robot options of one command line.
struct RobotChoice {
  enum class Kind { kMujoco, kDds };
  Kind kind = Kind::kMujoco;
  /// With kDds: everything but `expected`, which comes from the task.
  DdsRobotConfig dds;
  /// What the terminal operator does after an aborted episode (--on-fault).
  FaultPolicy on_fault = FaultPolicy::kAsk;
  /// The worker threads the robots need: one per cell (0 for MuJoCo: the
  /// --threads flag decides).
  int Cells() const {
    return kind == Kind::kDds ? static_cast<int>(dds.namespaces.size()) : 0;
  }
};

/// --robot, --robots, --dds-domain, --dds-config, --robot-timeout,
/// --state-timeout, --reset-timeout, --scene-reset-by-operator and, for
/// commands with a cell operator (optimize, resume), --on-fault.
void AddRobotOptions(po::options_description& options, bool with_operator = true);

/// Reads the robot options.
/// @throws UsageError naming the flag for a value out of range, a bad
///         namespace list, or DDS flags given with --robot mujoco.
RobotChoice ReadRobotOptions(const Invocation& in);

/// The component name of the chosen environment: "environment:mujoco" or
/// "environment:dds".
std::string EnvironmentComponent(const RobotChoice& robot);

/// The environments of `task` on the chosen robot: the MuJoCo simulation
/// in-process (loads the model), or a DDS factory that expects the task's
/// name, horizon, control period, threshold and unit (nothing connects
/// before Create).
/// @throws as MakeMujocoEnvironmentFactory / MakeDdsEnvironmentFactory.
std::unique_ptr<EnvironmentFactory> MakeEnvironmentFactory(const RobotChoice& robot,
                                                           const MujocoEnvironmentConfig& task);

}  // namespace boptgmm::cli
