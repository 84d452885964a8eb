#pragma once
// The optimize command's plan: everything a run needs, decided from flags
// (optimize, graph) or from a stored run's configuration (resume, export,
// evaluate --run) before any component starts, and the base policy it names.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "boptgmm/adapters/mujoco/mujoco_tasks.h"
#include "boptgmm/adapters/sqlite/sqlite_trial_store.h"
#include "boptgmm/application/optimize_settings.h"
#include "boptgmm/application/ports/environment.h"
#include "boptgmm/domain/demonstration.h"
#include "boptgmm/domain/em.h"
#include "boptgmm/domain/gmm.h"
#include "boptgmm/infrastructure/log.h"
#include "cli.h"
#include "robot_options.h"
#include "sensor_options.h"

namespace boptgmm::cli {

/// The flags of `optimize` (and `graph`): the run's settings, its base
/// policy and the run options.
po::options_description OptimizeOptions();
/// The flags of `resume`: --run and the run options.
po::options_description ResumeOptions();
/// --db, --threads, --synchronous, --format, the robot options
/// (robot_options.h) and the sensor options (sensor_options.h), shared by
/// optimize and resume.
void AddRunOptions(po::options_description& options);

/// The calibrated demonstration seed of each task (docs/tasks.md).
std::uint64_t DefaultDemoSeed(const std::string& task);

/// Everything the optimise command needs, decided from flags (or, for resume,
/// from the stored configuration) before any component starts.
struct Plan {
  std::string task = "drawer";
  std::string model_path;
  std::string db = "runs.db";
  SqliteTrialStoreOptions::Synchronous synchronous = SqliteTrialStoreOptions::Synchronous::kFull;
  int threads = 0;
  // Where episodes run; a run option like threads, never stored.
  RobotChoice robot;
  // Who judges success (--sensor); a run option too, never stored.
  SensorChoice sensor;
  bool json = false;
  bool resume = false;
  std::string run;
  OptimizeSettings settings;
  // Where the base policy comes from: "policy", "demos" or "demonstrator".
  std::string base_source = "demonstrator";
  std::string base_path;
  int demo_count = 10;
  std::uint64_t demo_seed = 1;
  EmOptions base_em;
  std::uint64_t fit_seed = 0;
  std::string command_line;
  // The run options this invocation set (robot, sensor, threads,
  // synchronous), as flags with a leading space each: what a printed resume
  // command repeats so the run continues on the same robot, judged by the
  // same sensor. Empty when all are at their defaults.
  std::string run_flags;
  LogLevel log_level = LogLevel::kWarning;

  bool NeedsDemonstrations() const {
    return !resume || settings.method == OptimizationMethod::kOnlineGmm;
  }

  /// Recorded with the run: how the base policy was made.
  RunConfiguration Extra() const;
};

/// Fills the run options (--db, --threads, --synchronous, --format, the
/// robot, the sensor) of a plan.
/// @throws UsageError naming the flag for a value out of range.
void ReadRunOptions(const Invocation& in, Plan* plan);

/// The plan of an `optimize` command line.
/// @throws UsageError naming the flag for a value out of range.
Plan PlanFromFlags(const Invocation& in);

/// Fills a resume plan from the stored run's configuration.
/// @throws ExternalError when a key the plan needs is missing.
void PlanFromStoredRun(const RunRecord& record, Plan* plan);

/// The base policy and, when they exist, the demonstrations it was fitted to.
struct BasePolicy {
  std::optional<Gmm> gmm;
  std::vector<Demonstration> demonstrations;
};

/// The plan's base policy: loaded from --policy, or fitted to --demos or to
/// demonstrations recorded with the task's scripted demonstrator. A resumed
/// plan gets only the demonstrations (its base policy is the stored one).
/// @throws ExternalError for unreadable files, NumericalError when EM fails.
BasePolicy MakeBasePolicy(const Plan& plan, const MujocoEnvironmentConfig& config,
                          const EnvironmentFactory& environments, Logger& log);

}  // namespace boptgmm::cli
