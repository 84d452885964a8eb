#include "optimize_plan.h"

#include <string>
#include <utility>

#include "boptgmm/adapters/files/demo_csv.h"
#include "boptgmm/adapters/files/policy_json.h"
#include "boptgmm/adapters/mujoco/episode_csv.h"
#include "boptgmm/application/episodes.h"
#include "boptgmm/application/fit_policy.h"
#include "boptgmm/infrastructure/thread_pool.h"
#include "settings_flags.h"

namespace boptgmm::cli {
namespace {

// The base fit's field list: where the base policy comes from, in the order
// of the stored configuration (base.* keys, then model), each key stored only
// where it applies to the source.
template <typename Archive>
void VisitBaseFields(Plan& plan, Archive& archive) {
  archive(FieldInfo{.key = "base.source"}, &plan.base_source);
  archive(FieldInfo{.key = "base.path", .stored = plan.base_source != "demonstrator"},
          &plan.base_path);
  const bool demonstrator = plan.base_source == "demonstrator";
  archive(FieldInfo{.flag = "demo-count", .key = "base.demo_count", .value_name = "N",
                    .help = "demonstrations to record when neither --policy nor --demos is given",
                    .minimum = 1, .maximum = 1000, .stored = demonstrator},
          &plan.demo_count);
  archive(FieldInfo{.flag = "demo-seed", .key = "base.demo_seed", .value_name = "S",
                    .help = "seed of the recorded demonstrations (default: the task's "
                            "calibrated one)",
                    .stored = demonstrator, .flag_has_default = false},
          &plan.demo_seed);
  const bool fitted = plan.base_source != "policy";
  VisitEmField(plan.base_em, archive, "base.", "components", fitted);
  archive(FieldInfo{.flag = "fit-seed", .key = "base.fit_seed", .value_name = "S",
                    .help = "seed of the base fit's EM", .stored = fitted},
          &plan.fit_seed);
  VisitEmField(plan.base_em, archive, "base.", "reg_covar", fitted);
  VisitEmField(plan.base_em, archive, "base.", "n_init", fitted);
  archive(FieldInfo{.flag = "model", .key = "model", .value_name = "FILE",
                    .help = "MJCF model to load instead of the shipped one",
                    .stored = !plan.model_path.empty(), .flag_has_default = false},
          &plan.model_path);
}

// Demonstrations already in memory, as the fit use-case's source.
class LoadedDemos final : public DemoSource {
 public:
  LoadedDemos(const std::vector<Demonstration>& demonstrations, std::string description)
      : demonstrations_(demonstrations), description_(std::move(description)) {}

 private:
  std::vector<Demonstration> DoLoad() override { return demonstrations_; }
  std::string DoDescribe() const override { return description_; }
  const std::vector<Demonstration>& demonstrations_;
  std::string description_;
};

// Keeps the fitted document in memory: the base policy is stored with the
// run, not in a file of its own.
class KeptPolicy final : public PolicyStore {
 public:
  std::optional<PolicyDocument> document;

 private:
  void DoSave(const PolicyDocument& saved) override { document = saved; }
  PolicyDocument DoLoad() override { return *document; }
  std::string DoDescribe() const override { return "the run's base policy"; }
};

}  // namespace

void AddRunOptions(po::options_description& options) {
  options.add_options()
      ("db", po::value<std::string>()->value_name("FILE")->default_value("runs.db"),
       "SQLite database of runs (created when missing)")
      ("threads", po::value<int>()->value_name("M")->default_value(0),
       "worker threads for episodes (0: one per core); results do not depend on it")
      ("synchronous", po::value<std::string>()->value_name("MODE")->default_value("full"),
       "SQLite synchronous mode: full (every episode survives a power cut) or normal")
      ("format", po::value<std::string>()->value_name("FMT")->default_value("text"),
       "final summary as text or json");
  AddRobotOptions(options);
  AddSensorOptions(options);
}

po::options_description OptimizeOptions() {
  po::options_description options("Options");
  OptimizeSettings settings;
  Plan plan;
  FlagDeclarer flags(options);
  VisitOptimizeFields(settings, flags);
  options.add_options()
      ("run", po::value<std::string>()->value_name("NAME"),
       "run name (default: <task>-<method>-s<seed>)")
      ("baseline", po::value<std::string>()->value_name("B"),
       "online-gmm: the naive baseline (refit on demos + successful rollouts)")
      ("policy", po::value<std::string>()->value_name("FILE"), "base policy JSON")
      ("demos", po::value<std::string>()->value_name("FILE"), "demonstrations CSV to fit");
  VisitBaseFields(plan, flags);
  AddRunOptions(options);
  return options;
}

po::options_description ResumeOptions() {
  po::options_description options("Options");
  options.add_options()("run", po::value<std::string>()->value_name("NAME")->required(),
                        "the run to continue");
  AddRunOptions(options);
  return options;
}

// The calibrated demonstration seed of each task (docs/tasks.md).
std::uint64_t DefaultDemoSeed(const std::string& task) { return task == "drawer" ? 1 : 2; }

RunConfiguration Plan::Extra() const {
  RunConfiguration extra;
  ConfigurationWriter writer(&extra);
  Plan copy = *this;  // field lists visit mutable structs
  VisitBaseFields(copy, writer);
  return extra;
}

namespace {

// The flags among the run options that `in` set (on the command line or
// from a config file), rendered back as flags. Their names come from the
// option declarations themselves, so a new robot or sensor flag is repeated
// without a list to keep in step. --db and --format are not repeated: the
// resume command names the database itself, and the format is the caller's.
std::string RunFlagsToRepeat(const Invocation& in) {
  po::options_description run_options;
  AddRunOptions(run_options);
  std::string flags;
  for (const auto& option : run_options.options()) {
    const std::string& name = option->long_name();
    if (name == "db" || name == "format") continue;
    const auto found = in.values.find(name);
    if (found == in.values.end() || found->second.empty() || found->second.defaulted()) continue;
    const boost::any& value = found->second.value();
    if (const auto* text = boost::any_cast<std::string>(&value)) {
      flags += " --" + name + " " + ShellQuote(*text);
    } else if (const auto* integer = boost::any_cast<int>(&value)) {
      flags += " --" + name + " " + std::to_string(*integer);
    } else if (const auto* number = boost::any_cast<double>(&value)) {
      flags += " --" + name + " " + FormatExact(*number);
    } else if (const auto* on = boost::any_cast<bool>(&value)) {
      if (*on) flags += " --" + name;
    } else {
      throw InvalidArgument("RunFlagsToRepeat: --" + name + " has a type it cannot render");
    }
  }
  return flags;
}

}  // namespace

void ReadRunOptions(const Invocation& in, Plan* plan) {
  plan->db = Get<std::string>(in, "db");
  plan->threads = Get<int>(in, "threads");
  if (const std::string error = ThreadPoolWorkersError(plan->threads); !error.empty()) {
    throw UsageError("--threads " + error);
  }
  const std::string synchronous = Get<std::string>(in, "synchronous");
  if (synchronous != "full" && synchronous != "normal") {
    throw UsageError("--synchronous must be full or normal, got '" + synchronous + "'");
  }
  plan->synchronous = synchronous == "full" ? SqliteTrialStoreOptions::Synchronous::kFull
                                            : SqliteTrialStoreOptions::Synchronous::kNormal;
  plan->json = IsJsonFormat(Get<std::string>(in, "format"));
  plan->robot = ReadRobotOptions(in);
  plan->sensor = ReadSensorOptions(in);
  // One worker per robot cell: a cell runs one episode at a time.
  if (plan->robot.Cells() > 0) plan->threads = plan->robot.Cells();
  plan->threads = SensorWorkers(plan->sensor, plan->threads, plan->robot.Cells());
  plan->command_line = in.command_line;
  plan->run_flags = RunFlagsToRepeat(in);
  plan->log_level = in.log_level;
}

Plan PlanFromFlags(const Invocation& in) {
  Plan plan;
  ReadRunOptions(in, &plan);
  OptimizeSettings& settings = plan.settings;
  const FlagReader flags(in);
  VisitOptimizeFields(settings, flags);
  VisitBaseFields(plan, flags);
  plan.task = settings.task;
  try {
    (void)DefaultTaskParameters(plan.task);
  } catch (const InvalidArgument& e) {
    throw UsageError(std::string("--task: ") + e.what());
  }
  if (in.values.count("baseline")) {
    const std::string baseline = Get<std::string>(in, "baseline");
    if (baseline != "online-gmm") {
      throw UsageError("--baseline must be online-gmm, got '" + baseline + "'");
    }
    settings.method = OptimizationMethod::kOnlineGmm;
  }
  if (in.values.count("policy") && in.values.count("demos")) {
    throw UsageError("give --policy or --demos, not both");
  }
  if (in.values.count("policy")) {
    if (settings.method == OptimizationMethod::kOnlineGmm) {
      throw UsageError("--baseline online-gmm refits on demonstrations: give --demos, not --policy");
    }
    plan.base_source = "policy";
    plan.base_path = Get<std::string>(in, "policy");
  } else if (in.values.count("demos")) {
    plan.base_source = "demos";
    plan.base_path = Get<std::string>(in, "demos");
  }
  if (!in.values.count("demo-seed")) plan.demo_seed = DefaultDemoSeed(plan.task);
  // Refits use the base fit's EM settings.
  settings.refit_em = plan.base_em;
  // The checks that span two flags, named by both (IsValid below names fields).
  if (settings.training_episodes < settings.episodes_per_trial) {
    throw UsageError("--episodes " + std::to_string(settings.training_episodes) +
                     " is below one trial of --eval-episodes " +
                     std::to_string(settings.episodes_per_trial));
  }
  const UpdateOperators& operators = settings.update.operators;
  if ((operators.eig || operators.rank1) && !(settings.update.sigma < 1.0)) {
    throw UsageError("--sigma must be < 1 with eig or rank1 in --update (factors 1 - sigma stay "
                     "positive), got " + FormatExact(settings.update.sigma));
  }
  std::string error;
  if (!settings.IsValid(&error)) throw UsageError(error);
  plan.run = in.values.count("run") ? Get<std::string>(in, "run")
                                    : plan.task + "-" + ToString(settings.method) + "-s" +
                                          std::to_string(settings.seed);
  if (!IsValidRunName(plan.run)) {
    throw UsageError("--run '" + plan.run + "' is not a valid name (1-64 of A-Z a-z 0-9 _ . -)");
  }
  return plan;
}

void PlanFromStoredRun(const RunRecord& record, Plan* plan) {
  const RunConfiguration& stored = record.definition.configuration;
  try {
    plan->settings = SettingsFromConfiguration(stored);
    ConfigurationReader reader(stored);
    VisitBaseFields(*plan, reader);
  } catch (const InvalidArgument& e) {
    throw ExternalError("run '" + record.definition.name + "': " + e.what());
  }
  plan->task = plan->settings.task;
}

BasePolicy MakeBasePolicy(const Plan& plan, const MujocoEnvironmentConfig& config,
                          const EnvironmentFactory& environments, Logger& log) {
  BasePolicy base;
  if (plan.base_source == "policy") {
    base.gmm = MakeJsonPolicyStore({.path = plan.base_path})->Load().gmm;
    return base;
  }
  std::string origin;
  if (plan.base_source == "demos") {
    base.demonstrations = MakeDemoCsvReader({.path = plan.base_path})->Load();
    origin = plan.base_path;
  } else {
    const auto environment = environments.Create();
    const auto demonstrator = MakeScriptedDemonstrator(config.task);
    int attempts = 0;
    base.demonstrations = ToDemonstrations(RecordSuccessfulEpisodes(
        *environment, *demonstrator, plan.demo_count, plan.demo_seed, &attempts));
    log.Info("recorded " + std::to_string(plan.demo_count) + " " + plan.task +
             " demonstrations in " + std::to_string(attempts) + " attempts (seed " +
             std::to_string(plan.demo_seed) + ")");
    origin = std::to_string(plan.demo_count) + " recorded " + plan.task + " demonstrations";
  }
  // A resumed run's base policy is the stored one; only its demonstrations
  // (for refits) are needed again.
  if (plan.resume) return base;
  LoadedDemos demos(base.demonstrations, origin);
  KeptPolicy kept;
  const FitPolicyResult fit =
      FitPolicy(demos, kept).Run({.em = plan.base_em, .training_rows = {}, .seed = plan.fit_seed},
                                 Provenance{});
  log.Info("fitted the base policy: K = " + std::to_string(plan.base_em.num_components) + ", " +
           std::to_string(fit.summary().iterations) + " EM iterations, mean log-likelihood " +
           Format(fit.summary().mean_log_likelihood));
  base.gmm = fit.document.gmm;
  return base;
}

}  // namespace boptgmm::cli
