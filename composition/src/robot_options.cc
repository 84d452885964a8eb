#include "robot_options.h"

#include <unistd.h>

#include <cmath>
#include <string>
#include <vector>

namespace boptgmm::cli {
namespace {

// The flags that only mean something with --robot dds.
constexpr const char* kDdsFlags[] = {"robots",        "dds-domain",    "dds-config",
                                     "robot-timeout", "state-timeout", "reset-timeout",
                                     "scene-reset-by-operator"};

std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> items;
  std::string item;
  for (char c : text) {
    if (c == ',') {
      items.push_back(item);
      item.clear();
    } else {
      item += c;
    }
  }
  items.push_back(item);
  return items;
}

// Who this optimiser is, in its heartbeats: a second controller on a cell
// names the first one by this.
std::string ControllerName() {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) host[0] = '\0';
  return "bopt-gmm pid " + std::to_string(getpid()) + (host[0] != '\0' ? " on " + std::string(host) : "");
}

std::chrono::duration<double> Timeout(const Invocation& in, const char* flag) {
  const double seconds = Get<double>(in, flag);
  if (!std::isfinite(seconds) || !(seconds > 0.0) || seconds > 1e6) {
    throw UsageError(std::string("--") + flag + " must be in (0, 1e6] seconds, got " +
                     FormatExact(seconds));
  }
  return std::chrono::duration<double>(seconds);
}

// A flag given on the command line or in the config file (not defaulted).
bool Given(const Invocation& in, const char* flag) {
  const auto found = in.values.find(flag);
  return found != in.values.end() && !found->second.defaulted();
}

}  // namespace

void AddRobotOptions(po::options_description& options, bool with_operator) {
  const DdsRobotConfig defaults;
  options.add_options()
      ("robot", po::value<std::string>()->value_name("R")->default_value("mujoco"),
       "where episodes run: mujoco (in-process simulation) or dds (robots over Cyclone DDS, "
       "docs/robots_optimizer.md); not stored with the run")
      ("robots", po::value<std::string>()->value_name("NS,...")->default_value("robot"),
       "with --robot dds: the robot cells' ROS 2 namespaces, one episode at a time per cell "
       "(the worker count becomes the number of cells)")
      ("dds-domain", po::value<int>()->value_name("D")->default_value(defaults.domain_id),
       "with --robot dds: DDS domain id (0-232), as ROS_DOMAIN_ID")
      ("dds-config", po::value<std::string>()->value_name("URI|XML"),
       "with --robot dds: Cyclone DDS configuration, a URI (file:///...) or the XML itself "
       "(default: CYCLONEDDS_URI or Cyclone's defaults)")
      ("robot-timeout",
       po::value<double>()->value_name("SEC")->default_value(defaults.robot_timeout.count(), "10"),
       "with --robot dds: how long to wait for each robot to answer at the start")
      ("state-timeout",
       po::value<double>()->value_name("SEC")->default_value(defaults.state_timeout.count(),
                                                              "0.15"),
       "with --robot dds: a state older than this aborts the episode (at least one period)")
      ("reset-timeout",
       po::value<double>()->value_name("SEC")->default_value(defaults.reset_timeout.count(), "60"),
       "with --robot dds: how long a reset may take (a person may be resetting the scene)")
      ("scene-reset-by-operator", po::bool_switch()->default_value(false),
       "with --robot dds: a person resets the scene before every episode (asked on the "
       "terminal)");
  if (!with_operator) return;
  options.add_options()
      ("on-fault", po::value<std::string>()->value_name("WHAT")->default_value("ask"),
       "after an aborted episode (robot lost or faulted): ask (on the terminal: Enter runs it "
       "again, q stops), retry (run it again, at most 5 times in a row) or stop; a stopped "
       "run can be resumed");
}

RobotChoice ReadRobotOptions(const Invocation& in) {
  RobotChoice robot;
  try {
    if (in.values.count("on-fault")) {
      robot.on_fault = FaultPolicyFromString(Get<std::string>(in, "on-fault"));
    }
  } catch (const InvalidArgument& e) {
    throw UsageError(std::string("--on-fault: ") + e.what());
  }
  const std::string kind = Get<std::string>(in, "robot");
  if (kind == "mujoco") {
    for (const char* flag : kDdsFlags) {
      if (Given(in, flag)) {
        throw UsageError(std::string("--") + flag + " needs --robot dds (episodes run in-process " +
                         "with --robot mujoco)");
      }
    }
    return robot;
  }
  if (kind != "dds") throw UsageError("--robot must be mujoco or dds, got '" + kind + "'");
  robot.kind = RobotChoice::Kind::kDds;
  DdsRobotConfig& dds = robot.dds;
  const std::string robots = Get<std::string>(in, "robots");
  dds.namespaces = SplitList(robots);
  for (const std::string& name : dds.namespaces) {
    if (name.empty()) {
      throw UsageError("--robots '" + robots +
                       "' has an empty entry; give one namespace per cell, e.g. --robots "
                       "cell1,cell2");
    }
  }
  dds.controller_name = ControllerName();
  dds.domain_id = Get<int>(in, "dds-domain");
  if (in.values.count("dds-config")) dds.cyclone_config = Get<std::string>(in, "dds-config");
  dds.robot_timeout = Timeout(in, "robot-timeout");
  dds.state_timeout = Timeout(in, "state-timeout");
  dds.reset_timeout = Timeout(in, "reset-timeout");
  dds.scene_reset_by_operator = Get<bool>(in, "scene-reset-by-operator");
  // The expected task is not known yet; check the rest against a placeholder.
  DdsRobotConfig check = dds;
  check.expected = {.name = "task", .success_threshold = 0.1, .progress_unit = "m"};
  std::string error;
  if (!check.IsValid(&error)) {
    const std::pair<const char*, const char*> fields[] = {
        {"namespace", "--robots"},           {"domain_id", "--dds-domain"},
        {"robot_timeout", "--robot-timeout"}, {"state_timeout", "--state-timeout"},
        {"reset_timeout", "--reset-timeout"}};
    for (const auto& [field, flag] : fields) {
      if (error.find(field) != std::string::npos) throw UsageError(std::string(flag) + ": " + error);
    }
    throw UsageError(error);
  }
  return robot;
}

std::string EnvironmentComponent(const RobotChoice& robot) {
  return robot.kind == RobotChoice::Kind::kDds ? "environment:dds" : "environment:mujoco";
}

std::unique_ptr<EnvironmentFactory> MakeEnvironmentFactory(const RobotChoice& robot,
                                                           const MujocoEnvironmentConfig& task) {
  if (robot.kind == RobotChoice::Kind::kMujoco) return MakeMujocoEnvironmentFactory(task);
  DdsRobotConfig config = robot.dds;
  config.expected.name = task.task.name;
  config.expected.horizon = task.controller.horizon;
  // The same arithmetic as the simulation's, so observation times agree bit
  // for bit with an in-process run.
  config.expected.control_period =
      std::chrono::duration<double>(1.0 / task.controller.control_rate_hz);
  config.expected.success_threshold = task.task.success_threshold;
  config.expected.progress_unit = task.task.progress_unit;
  return MakeDdsEnvironmentFactory(config);
}

}  // namespace boptgmm::cli
