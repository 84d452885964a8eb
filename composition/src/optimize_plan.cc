#include "optimize_plan.h"

#include <string>

#include "boptgmm/adapters/files/demo_csv.h"
#include "boptgmm/adapters/files/policy_json.h"
#include "boptgmm/adapters/mujoco/episode_csv.h"
#include "boptgmm/application/episodes.h"
#include "boptgmm/domain/random.h"

namespace boptgmm::cli {
namespace {

int PositiveFlag(const Invocation& in, const char* name) {
  const int value = Get<int>(in, name);
  if (value < 1) throw UsageError(std::string("--") + name + " must be >= 1, got " +
                                  std::to_string(value));
  return value;
}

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
}

po::options_description OptimizeOptions() {
  po::options_description options("Options");
  options.add_options()
      ("task", po::value<std::string>()->value_name("T")->default_value("drawer"),
       "hatch, drawer or door")
      ("model", po::value<std::string>()->value_name("FILE"),
       "MJCF model to load instead of the shipped one")
      ("run", po::value<std::string>()->value_name("NAME"),
       "run name (default: <task>-<method>-s<seed>)")
      ("baseline", po::value<std::string>()->value_name("B"),
       "online-gmm: the naive baseline (refit on demos + successful rollouts)")
      ("policy", po::value<std::string>()->value_name("FILE"), "base policy JSON")
      ("demos", po::value<std::string>()->value_name("FILE"), "demonstrations CSV to fit")
      ("demo-count", po::value<int>()->value_name("N")->default_value(10),
       "demonstrations to record when neither --policy nor --demos is given")
      ("demo-seed", po::value<std::string>()->value_name("S"),
       "seed of the recorded demonstrations (default: the task's calibrated one)")
      ("components", po::value<int>()->value_name("K")->default_value(5), "GMM components")
      ("fit-seed", po::value<std::string>()->value_name("S")->default_value("0"),
       "seed of the base fit's EM")
      ("reg-covar", po::value<double>()->value_name("R")->default_value(1e-6),
       "EM covariance regularisation")
      ("n-init", po::value<int>()->value_name("N")->default_value(1), "EM restarts")
      ("update", po::value<std::string>()->value_name("OPS")->default_value("means+eig"),
       "update operators joined by '+': weights, means, eig, rxyz, rank1")
      ("block", po::value<std::string>()->value_name("B")->default_value("cross"),
       "covariance block of eig/rxyz/rank1: state (Σ_s) or cross (Σ_ṡs)")
      ("weight-bound", po::value<double>()->value_name("W")->default_value(0.1),
       "weights update bound")
      ("mean-bound", po::value<double>()->value_name("M")->default_value(0.05),
       "means update bound (m)")
      ("means-include-velocity", po::bool_switch(), "means also shift the velocity part")
      ("sigma", po::value<double>()->value_name("S")->default_value(0.1),
       "eig factors in [1-S, 1+S], rotations in [-S, S] rad")
      ("strategy", po::value<std::string>()->value_name("S")->default_value("smac"),
       "smac (random-forest BO) or random (random search)")
      ("confidence", po::value<double>()->value_name("C")->default_value(0.95),
       "confidence that a point beats the base before it becomes the incumbent")
      ("prior-strength", po::value<double>()->value_name("E")->default_value(16.0),
       "weight in episodes of the prior centring every point on the base's success rate")
      ("episodes", po::value<int>()->value_name("N")->default_value(500),
       "training-episode budget")
      ("eval-episodes", po::value<int>()->value_name("J")->default_value(8),
       "episodes per trial")
      ("deep-eval-episodes", po::value<int>()->value_name("M")->default_value(50),
       "held-out episodes of each deep evaluation")
      ("target", po::value<double>()->value_name("P"),
       "stop once a deep-evaluated incumbent reaches this success rate (0-1]")
      ("online-eval-interval", po::value<int>()->value_name("B")->default_value(5),
       "online-gmm: deep-evaluate after every B batches")
      ("seed", po::value<std::string>()->value_name("S")->default_value("0"), "run seed");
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
  RunConfiguration extra = {{"base.source", base_source}};
  if (base_source != "demonstrator") extra.emplace_back("base.path", base_path);
  if (base_source == "demonstrator") {
    extra.emplace_back("base.demo_count", std::to_string(demo_count));
    extra.emplace_back("base.demo_seed", std::to_string(demo_seed));
  }
  if (base_source != "policy") {
    extra.emplace_back("base.components", std::to_string(base_em.num_components));
    extra.emplace_back("base.fit_seed", std::to_string(fit_seed));
    extra.emplace_back("base.reg_covar", FormatExact(base_em.reg_covar));
    extra.emplace_back("base.n_init", std::to_string(base_em.n_init));
  }
  if (!model_path.empty()) extra.emplace_back("model", model_path);
  return extra;
}

void ReadRunOptions(const Invocation& in, Plan* plan) {
  plan->db = Get<std::string>(in, "db");
  plan->threads = Get<int>(in, "threads");
  if (plan->threads < 0) {
    throw UsageError("--threads must be >= 0, got " + std::to_string(plan->threads));
  }
  const std::string synchronous = Get<std::string>(in, "synchronous");
  if (synchronous != "full" && synchronous != "normal") {
    throw UsageError("--synchronous must be full or normal, got '" + synchronous + "'");
  }
  plan->synchronous = synchronous == "full" ? SqliteTrialStoreOptions::Synchronous::kFull
                                            : SqliteTrialStoreOptions::Synchronous::kNormal;
  plan->json = IsJsonFormat(Get<std::string>(in, "format"));
  plan->command_line = in.command_line;
  plan->log_level = in.log_level;
}

Plan PlanFromFlags(const Invocation& in) {
  Plan plan;
  ReadRunOptions(in, &plan);
  plan.task = Get<std::string>(in, "task");
  try {
    (void)DefaultTaskParameters(plan.task);
  } catch (const InvalidArgument& e) {
    throw UsageError(std::string("--task: ") + e.what());
  }
  if (in.values.count("model")) plan.model_path = Get<std::string>(in, "model");
  OptimizeSettings& settings = plan.settings;
  settings.task = plan.task;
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
  plan.demo_count = PositiveFlag(in, "demo-count");
  plan.demo_seed = in.values.count("demo-seed")
                       ? ParseSeed(Get<std::string>(in, "demo-seed"), "--demo-seed")
                       : DefaultDemoSeed(plan.task);
  plan.base_em.num_components = PositiveFlag(in, "components");
  plan.base_em.reg_covar = RequireFinite(Get<double>(in, "reg-covar"), "--reg-covar");
  plan.base_em.n_init = PositiveFlag(in, "n-init");
  plan.fit_seed = ParseSeed(Get<std::string>(in, "fit-seed"), "--fit-seed");
  try {
    settings.update.operators = UpdateOperators::Parse(Get<std::string>(in, "update"));
  } catch (const InvalidArgument& e) {
    throw UsageError(std::string("--update: ") + e.what());
  }
  const std::string block = Get<std::string>(in, "block");
  if (block != "state" && block != "cross") {
    throw UsageError("--block must be state or cross, got '" + block + "'");
  }
  settings.update.block = block == "state" ? CovarianceBlock::kState : CovarianceBlock::kCross;
  settings.update.weight_bound = RequireFinite(Get<double>(in, "weight-bound"), "--weight-bound");
  settings.update.mean_bound = RequireFinite(Get<double>(in, "mean-bound"), "--mean-bound");
  settings.update.means_include_velocity = Get<bool>(in, "means-include-velocity");
  settings.update.sigma = RequireFinite(Get<double>(in, "sigma"), "--sigma");
  const std::string strategy = Get<std::string>(in, "strategy");
  if (strategy != "smac" && strategy != "random") {
    throw UsageError("--strategy must be smac or random, got '" + strategy + "'");
  }
  settings.strategy = strategy == "smac" ? StrategyKind::kSmac : StrategyKind::kRandom;
  settings.recommendation_confidence = RequireFinite(Get<double>(in, "confidence"), "--confidence");
  settings.recommendation_prior_strength =
      RequireFinite(Get<double>(in, "prior-strength"), "--prior-strength");
  settings.training_episodes = PositiveFlag(in, "episodes");
  settings.episodes_per_trial = PositiveFlag(in, "eval-episodes");
  settings.deep_eval_episodes = PositiveFlag(in, "deep-eval-episodes");
  if (in.values.count("target")) {
    settings.target_success = RequireFinite(Get<double>(in, "target"), "--target");
  }
  settings.online_eval_interval = PositiveFlag(in, "online-eval-interval");
  settings.refit_em = plan.base_em;
  settings.seed = ParseSeed(Get<std::string>(in, "seed"), "--seed");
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

// Fills a resume plan from the stored run's configuration.
void PlanFromStoredRun(const RunRecord& record, Plan* plan) {
  const RunConfiguration& stored = record.definition.configuration;
  plan->settings = SettingsFromConfiguration(stored);
  plan->task = plan->settings.task;
  const auto value = [&](const char* key) {
    const auto found = ConfigurationValue(stored, key);
    if (!found) {
      throw ExternalError("run '" + record.definition.name + "' lacks configuration key '" +
                          key + "'");
    }
    return *found;
  };
  plan->base_source = value("base.source");
  if (plan->base_source != "demonstrator") plan->base_path = value("base.path");
  if (plan->base_source == "demonstrator") {
    plan->demo_count = std::stoi(value("base.demo_count"));
    plan->demo_seed = std::stoull(value("base.demo_seed"));
  }
  if (plan->base_source != "policy") {
    plan->base_em.num_components = std::stoi(value("base.components"));
    plan->fit_seed = std::stoull(value("base.fit_seed"));
    plan->base_em.reg_covar = std::stod(value("base.reg_covar"));
    plan->base_em.n_init = std::stoi(value("base.n_init"));
  }
  if (const auto model = ConfigurationValue(stored, "model")) plan->model_path = *model;
}

BasePolicy MakeBasePolicy(const Plan& plan, const MujocoEnvironmentConfig& config,
                          const EnvironmentFactory& environments, Logger& log) {
  BasePolicy base;
  if (plan.base_source == "policy") {
    base.gmm = MakeJsonPolicyStore({.path = plan.base_path})->Load().gmm;
    return base;
  }
  if (plan.base_source == "demos") {
    base.demonstrations = MakeDemoCsvReader({.path = plan.base_path})->Load();
  } else {
    const auto environment = environments.Create();
    const auto demonstrator = MakeScriptedDemonstrator(config.task);
    int attempts = 0;
    base.demonstrations = ToDemonstrations(RecordSuccessfulEpisodes(
        *environment, *demonstrator, plan.demo_count, plan.demo_seed, &attempts));
    log.Info("recorded " + std::to_string(plan.demo_count) + " " + plan.task +
             " demonstrations in " + std::to_string(attempts) + " attempts (seed " +
             std::to_string(plan.demo_seed) + ")");
  }
  // A resumed run's base policy is the stored one; only its demonstrations
  // (for refits) are needed again.
  if (plan.resume) return base;
  RandomEngine rng(plan.fit_seed);
  const EmResult fit = FitGmm(BuildTrainingRows(base.demonstrations), 3, plan.base_em, rng);
  log.Info("fitted the base policy: K = " + std::to_string(plan.base_em.num_components) + ", " +
           std::to_string(fit.summary.iterations) + " EM iterations, mean log-likelihood " +
           Format(fit.summary.mean_log_likelihood));
  base.gmm = fit.gmm;
  return base;
}

}  // namespace boptgmm::cli
