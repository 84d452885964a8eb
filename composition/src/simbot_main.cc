// bopt-gmm-simbot: a simulated robot that serves one MuJoCo task over the DDS
// robot protocol (docs/robots.md), as a robot driver would, so the
// real-robot path can be tried and tested without a robot.

#include <charconv>
#include <cmath>
#include <iostream>
#include <string>
#include <string_view>
#include <vector>

#include <boost/program_options.hpp>

#include "boptgmm/adapters/dds/dds_robot_server.h"
#include "boptgmm/adapters/mujoco/mujoco_tasks.h"
#include "boptgmm/domain/errors.h"
#include "boptgmm/infrastructure/signals.h"

namespace {

namespace po = boost::program_options;
using boptgmm::RobotFaultInjection;
using boptgmm::RobotFaultKind;

constexpr int kExitSuccess = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;

// A flag the user got wrong (exit code 2).
class UsageError : public boptgmm::Error {
 public:
  using Error::Error;
};

struct FaultName {
  const char* name;
  RobotFaultKind kind;
};

constexpr FaultName kFaultNames[] = {
    {"drop-state", RobotFaultKind::kDropState},       {"freeze", RobotFaultKind::kFreeze},
    {"exit", RobotFaultKind::kExit},                  {"delay-commands", RobotFaultKind::kDelayCommands},
    {"fault-status", RobotFaultKind::kFaultStatus},   {"clear", RobotFaultKind::kClear},
};

std::uint32_t ParseCount(std::string_view text, const std::string& spec, const char* key) {
  std::uint32_t value = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc() || ptr != end) {
    throw UsageError("--fault '" + spec + "': " + key + "=" + std::string(text) +
                     " is not an integer in [0, 4294967295]");
  }
  return value;
}

// KIND[:after=STEPS][,ms=N][,message=TEXT]; the message runs to the end.
RobotFaultInjection ParseFault(const std::string& spec) {
  RobotFaultInjection fault;
  const std::size_t colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  bool known = false;
  for (const FaultName& f : kFaultNames) {
    if (kind == f.name) {
      fault.kind = f.kind;
      known = true;
    }
  }
  if (!known) {
    throw UsageError("--fault '" + spec + "': unknown kind '" + kind +
                     "' (drop-state, freeze, exit, delay-commands, fault-status, clear)");
  }
  std::string_view rest;
  if (colon != std::string::npos) rest = std::string_view(spec).substr(colon + 1);
  while (!rest.empty()) {
    const std::size_t equals = rest.find('=');
    if (equals == std::string_view::npos) {
      throw UsageError("--fault '" + spec + "': '" + std::string(rest) + "' is not key=value");
    }
    const std::string_view key = rest.substr(0, equals);
    std::string_view value = rest.substr(equals + 1);
    if (key == "message") {
      fault.message = std::string(value);
      break;
    }
    const std::size_t comma = value.find(',');
    rest = comma == std::string_view::npos ? std::string_view() : value.substr(comma + 1);
    value = value.substr(0, comma);
    if (key == "after") {
      fault.after_steps = ParseCount(value, spec, "after");
    } else if (key == "ms") {
      fault.duration_ms = ParseCount(value, spec, "ms");
    } else {
      throw UsageError("--fault '" + spec + "': unknown key '" + std::string(key) +
                       "' (after, ms, message)");
    }
  }
  return fault;
}

po::options_description Options() {
  po::options_description options("Options");
  options.add_options()
      ("help", "print this help and exit")
      ("task", po::value<std::string>()->value_name("T"), "hatch, drawer or door (required)")
      ("namespace", po::value<std::string>()->value_name("NS")->default_value("robot"),
       "ROS 2 namespace of the topics (rt/NS/ee_pose, ...)")
      ("dds-domain", po::value<int>()->value_name("N")->default_value(0), "DDS domain id, 0..232")
      ("mode", po::value<std::string>()->value_name("M")->default_value("lock-step"),
       "lock-step (one step per command, deterministic) or real-time (own clock)")
      ("time-scale", po::value<double>()->value_name("X")->default_value(1.0),
       "real-time mode: run the robot clock X times faster than the wall clock, (0, 100]")
      ("watchdog", po::value<double>()->value_name("S")->default_value(0.2, "0.2"),
       "real-time mode: zero velocity once the newest command is older than S seconds")
      ("dds-config", po::value<std::string>()->value_name("CFG")->default_value(""),
       "Cyclone DDS configuration: a URI (file:///...) or XML text; empty: CYCLONEDDS_URI")
      ("run-past-success", po::bool_switch()->default_value(false),
       "do not end an episode when the task's joint reaches its threshold: run on until the "
       "optimiser stops it, as a real cell whose success an external sensor judges "
       "(bopt-gmm --sensor apriltag-sim)")
      ("model", po::value<std::string>()->value_name("FILE"),
       "MJCF model file (default: the task's shipped model)")
      ("fault", po::value<std::vector<std::string>>()->value_name("SPEC")->composing(),
       "inject a fault, repeatable: KIND[:after=STEPS][,ms=N][,message=TEXT], KIND one of "
       "drop-state, freeze, exit, delay-commands, fault-status, clear");
  return options;
}

void PrintUsage(std::ostream& out, const po::options_description& options) {
  out << "usage: bopt-gmm-simbot --task T [options]\n\n"
         "Serves one simulated MuJoCo task over the bopt-gmm DDS robot protocol\n"
         "(docs/robots.md), as a robot driver would: resets, state at the control\n"
         "rate, velocity commands, robot status, heartbeat watch, fault injection.\n"
         "Runs until SIGINT or SIGTERM.\n\n"
      << options << "\n";
}

int Run(int argc, char** argv) {
  const po::options_description options = Options();
  po::variables_map values;
  try {
    po::store(po::parse_command_line(argc, argv, options), values);
    po::notify(values);
  } catch (const po::error& e) {
    throw UsageError(e.what());
  }
  if (values.count("help") != 0) {
    PrintUsage(std::cout, options);
    return kExitSuccess;
  }
  if (values.count("task") == 0) throw UsageError("--task is required (hatch, drawer or door)");
  const std::string task = values["task"].as<std::string>();

  std::string error;
  boptgmm::DdsRobotServerConfig config;
  config.domain_id = values["dds-domain"].as<int>();
  config.robot_namespace = values["namespace"].as<std::string>();
  const std::string mode = values["mode"].as<std::string>();
  if (mode == "lock-step") {
    config.mode = boptgmm::DdsRobotMode::kLockStep;
  } else if (mode == "real-time") {
    config.mode = boptgmm::DdsRobotMode::kRealTime;
  } else {
    throw UsageError("--mode: '" + mode + "' is not one of lock-step, real-time");
  }
  if (config.domain_id < 0 || config.domain_id > 232) {
    throw UsageError("--dds-domain: " + std::to_string(config.domain_id) + " is outside 0..232");
  }
  {
    boptgmm::DdsRobotServerConfig namespace_only;
    namespace_only.robot_namespace = config.robot_namespace;
    if (!namespace_only.IsValid(&error)) throw UsageError("--namespace: " + error);
  }
  config.time_scale = values["time-scale"].as<double>();
  if (!(config.time_scale > 0.0 && config.time_scale <= 100.0)) {
    throw UsageError("--time-scale: " + std::to_string(config.time_scale) + " is outside (0, 100]");
  }
  const double watchdog = values["watchdog"].as<double>();
  if (!(watchdog > 0.0) || !std::isfinite(watchdog)) {
    throw UsageError("--watchdog: " + std::to_string(watchdog) + " s is not finite and > 0");
  }
  config.watchdog = std::chrono::duration<double>(watchdog);
  config.dds_config = values["dds-config"].as<std::string>();
  if (values.count("fault") != 0) {
    for (const std::string& spec : values["fault"].as<std::vector<std::string>>()) {
      config.faults.push_back(ParseFault(spec));
    }
  }
  if (!config.IsValid(&error)) throw UsageError(error);

  boptgmm::MujocoEnvironmentConfig simulation;
  try {
    simulation.task = boptgmm::DefaultTaskParameters(task);
  } catch (const boptgmm::InvalidArgument& e) {
    throw UsageError(std::string("--task: ") + e.what());
  }
  if (values.count("model") != 0) simulation.model_path = values["model"].as<std::string>();
  simulation.end_on_success = !values["run-past-success"].as<bool>();
  const auto factory = boptgmm::MakeMujocoEnvironmentFactory(simulation);
  const auto environment = factory->Create();

  boptgmm::SignalStopRequest stop;
  const boptgmm::DdsRobotServerSummary summary = boptgmm::ServeEnvironmentOverDds(
      config, *environment, stop, [&] {
        std::cout << "serving " << task << " on domain " << config.domain_id << " namespace "
                  << config.robot_namespace << " (" << boptgmm::ToString(config.mode) << ")"
                  << std::endl;
      });
  std::cerr << "bopt-gmm-simbot: stopped after " << summary.resets_accepted << " episodes, "
            << summary.steps << " steps\n";
  return kExitSuccess;
}

}  // namespace

int main(int argc, char** argv) {
  const char* prefix = "bopt-gmm-simbot: error: ";
  try {
    return Run(argc, argv);
  } catch (const UsageError& e) {
    std::cerr << prefix << e.what() << " (see 'bopt-gmm-simbot --help')\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << prefix << e.what() << "\n";
    return kExitFailure;
  }
}
