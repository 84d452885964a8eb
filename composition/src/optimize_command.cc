// bopt-gmm optimize / resume / graph: the main job, wired as a component
// graph (Boost.Graph via infrastructure) that starts in dependency order and
// stops in reverse.

#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "boptgmm/adapters/files/demo_csv.h"
#include "boptgmm/adapters/files/policy_json.h"
#include "boptgmm/adapters/mujoco/episode_csv.h"
#include "boptgmm/adapters/mujoco/mujoco_tasks.h"
#include "boptgmm/adapters/sqlite/sqlite_trial_store.h"
#include "boptgmm/application/episodes.h"
#include "boptgmm/application/optimize_run.h"
#include "boptgmm/domain/em.h"
#include "boptgmm/domain/random.h"
#include "boptgmm/infrastructure/clocks.h"
#include "component_graph.h"
#include "boptgmm/infrastructure/progress.h"
#include "boptgmm/infrastructure/signals.h"
#include "cli.h"
#include "optimize_commands.h"
#include "boptgmm/infrastructure/thread_pool_executor.h"

namespace boptgmm::cli {
namespace {

// Exit code of a run stopped by a signal: 128 + its number, as shells report
// it (130 for Ctrl-C, 143 for SIGTERM).
int InterruptedExitCode(const SignalStopRequest& signals) {
  return 128 + (signals.signal() != 0 ? signals.signal() : SIGINT);
}

const CommandInfo kOptimizeInfo{
    .name = "optimize",
    .synopsis = "[--task T] [--demos FILE | --policy FILE] [--update OPS] [--episodes N]\n"
                "       [--eval-episodes J] [--deep-eval-episodes M] [--seed S] [--db FILE]\n"
                "       [--run NAME] [--baseline online-gmm] [options]",
    .summary =
        "Improves a GMM policy on a simulated task and stores every episode in a SQLite\n"
        "database as it ends. The base policy comes from --policy, or is fitted (EM, K\n"
        "components) to --demos, or to demonstrations recorded with the task's scripted\n"
        "demonstrator. The base policy is deep-evaluated on M held-out episodes; then each\n"
        "trial applies one update proposed by Bayesian optimisation to the base GMM, runs\n"
        "J episodes and tells cost = 1 - success rate; every new incumbent is deep-evaluated\n"
        "on the same held-out episodes. Stops after N training episodes or at --target.\n"
        "With no arguments it runs the drawer task on the defaults into runs.db.\n"
        "Ctrl-C finishes the running episodes, stores them and prints the resume command.\n"
        "Running the same command again continues the run (a different configuration under\n"
        "the same --run name is refused, showing the difference).",
};

const CommandInfo kResumeInfo{
    .name = "resume",
    .synopsis = "--run NAME [--db FILE] [--threads M]",
    .summary =
        "Continues a stored run exactly where it stopped, with its stored configuration and\n"
        "base policy: stored episodes are not run again, and a simulated run continues\n"
        "bit-identically to one never interrupted. A finished run is reported and exits 0.",
};

const CommandInfo kExportInfo{
    .name = "export",
    .synopsis = "--run NAME --out FILE [--db FILE] [--evaluation N]",
    .summary =
        "Writes the policy of a stored run's incumbent (or of deep evaluation N; 0 is the base\n"
        "policy) as a policy JSON file, ready for `bopt-gmm evaluate --policy` or a robot. For\n"
        "an optimisation run it is the base GMM with the incumbent's update applied; for an\n"
        "online-gmm run the refit, rebuilt exactly from the stored rollouts.",
};

const CommandInfo kGraphInfo{
    .name = "graph",
    .synopsis = "[optimize options]",
    .summary =
        "Prints the components the optimize command wires for these options, and their\n"
        "dependencies, as a Graphviz DOT graph (edges point from a dependency to the\n"
        "component that needs it; components start in that order and stop in reverse).",
};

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

// Everything the optimise command needs, decided from flags (or, for resume,
// from the stored configuration) before any component starts.
struct Plan {
  std::string task = "drawer";
  std::string model_path;
  std::string db = "runs.db";
  SqliteTrialStoreOptions::Synchronous synchronous = SqliteTrialStoreOptions::Synchronous::kFull;
  int threads = 0;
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
  LogLevel log_level = LogLevel::kWarning;

  bool NeedsDemonstrations() const {
    return !resume || settings.method == OptimizationMethod::kOnlineGmm;
  }

  // Recorded with the run: how the base policy was made.
  RunConfiguration Extra() const {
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
};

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
  plan->command_line = in.command_line;
  plan->log_level = in.log_level;
}

int PositiveFlag(const Invocation& in, const char* name) {
  const int value = Get<int>(in, name);
  if (value < 1) throw UsageError(std::string("--") + name + " must be >= 1, got " +
                                  std::to_string(value));
  return value;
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

// The base policy and, when they exist, the demonstrations it was fitted to.
struct BasePolicy {
  std::optional<Gmm> gmm;
  std::vector<Demonstration> demonstrations;
};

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

// The running components. Each start action fills one member; each stop
// action releases it, so the graph's reverse order is the release order.
struct Wiring {
  std::unique_ptr<Logger> log;
  std::unique_ptr<SignalStopRequest> signals;
  std::unique_ptr<SystemClock> clock;
  std::unique_ptr<TrialStore> store;
  MujocoEnvironmentConfig environment_config;
  std::unique_ptr<EnvironmentFactory> environments;
  std::unique_ptr<ThreadPoolExecutor> executor;
  std::unique_ptr<ConsoleProgress> progress;
  BasePolicy base;
  std::unique_ptr<OptimizeRun> use_case;
};

void AddComponents(ComponentGraph& graph, Wiring& w, Plan& plan) {
  graph.Add("logger", {}, [&] { w.log = std::make_unique<Logger>(std::cerr, plan.log_level); },
            [&] { w.log.reset(); });
  graph.Add("signal-handler", {"logger"},
            [&] {
              w.signals = std::make_unique<SignalStopRequest>();
              // Output piped into `head` must not kill a run between two writes:
              // a closed pipe then only fails the write (progress never throws).
              std::signal(SIGPIPE, SIG_IGN);
            },
            [&] { w.signals.reset(); });
  graph.Add("clock", {}, [&] { w.clock = std::make_unique<SystemClock>(); },
            [&] { w.clock.reset(); });
  graph.Add("trial-store:sqlite", {"logger"},
            [&] {
              w.store = OpenSqliteTrialStore({.path = plan.db,
                                              .access = SqliteTrialStoreOptions::Access::kReadWrite,
                                              .synchronous = plan.synchronous});
              if (plan.resume) {
                const std::optional<RunRecord> record = w.store->FindRun(plan.run);
                if (!record) {
                  std::string known;
                  for (const RunRecord& r : w.store->ListRuns()) {
                    known += (known.empty() ? "" : ", ") + r.definition.name;
                  }
                  throw ExternalError(plan.db + ": no run named '" + plan.run + "' (runs: " +
                                      (known.empty() ? "none" : known) + ")");
                }
                PlanFromStoredRun(*record, &plan);
              }
            },
            [&] { w.store.reset(); });
  graph.Add("environment:mujoco", {"logger", "trial-store:sqlite"},
            [&] {
              w.environment_config.task = DefaultTaskParameters(plan.task);
              w.environment_config.model_path = plan.model_path;
              w.environments = MakeMujocoEnvironmentFactory(w.environment_config);
            },
            [&] { w.environments.reset(); });
  graph.Add("thread-pool", {}, [&] { w.executor = std::make_unique<ThreadPoolExecutor>(plan.threads); },
            [&] { w.executor.reset(); });
  graph.Add("base-policy", {"logger", "environment:mujoco"},
            [&] {
              if (plan.NeedsDemonstrations() || !plan.resume) {
                w.base = MakeBasePolicy(plan, w.environment_config, *w.environments, *w.log);
              }
            },
            [&] { w.base = {}; });
  graph.Add("progress", {"logger"},
            [&] {
              w.progress = std::make_unique<ConsoleProgress>(
                  std::cerr, ConsoleProgressOptions{.interactive = isatty(STDERR_FILENO) == 1});
            },
            [&] { w.progress.reset(); });
  graph.Add("optimize", {"trial-store:sqlite", "environment:mujoco", "thread-pool", "clock",
                         "signal-handler", "progress", "base-policy"},
            [&] {
              w.use_case = std::make_unique<OptimizeRun>(OptimizePorts{
                  *w.store, *w.environments, *w.executor, *w.clock, *w.signals, *w.progress});
            },
            [&] { w.use_case.reset(); });
}

std::string ResumeCommand(const Plan& plan) {
  return "bopt-gmm resume --db " + plan.db + " --run " + plan.run;
}

std::string Percent(const std::optional<EvaluationRecord>& evaluation) {
  if (!evaluation || evaluation->episodes == 0) return "--";
  const ProportionInterval interval = WilsonInterval(evaluation->successes, evaluation->episodes);
  std::ostringstream out;
  out << Format(100.0 * evaluation->successes / evaluation->episodes, 3) << " % ("
      << evaluation->successes << "/" << evaluation->episodes << ", 95 % CI "
      << Format(100.0 * interval.low, 3) << "-" << Format(100.0 * interval.high, 3) << " %)";
  return out.str();
}

void PrintOutcome(const Plan& plan, const OptimizeOutcome& outcome) {
  const char* ending = outcome.ending == RunEnding::kFinished          ? "finished"
                       : outcome.ending == RunEnding::kAlreadyFinished ? "already finished"
                                                                       : "interrupted";
  if (plan.json) {
    JsonOut out;
    out.BeginObject()
        .Key("run").String(outcome.run)
        .Key("task").String(plan.task)
        .Key("method").String(ToString(plan.settings.method))
        .Key("seed").Unsigned(plan.settings.seed)
        .Key("held_out_seed").Unsigned(HeldOutSeed(plan.settings.seed))
        .Key("ending").String(ending)
        .Key("trials").Integer(outcome.trials)
        .Key("training_episodes").Integer(outcome.training_episodes)
        .Key("episodes_run").Integer(outcome.episodes_run);
    for (const auto& [key, evaluation] :
         {std::pair{"base", outcome.base}, std::pair{"incumbent", outcome.incumbent}}) {
      out.Key(key);
      if (!evaluation) {
        out.BeginObject().EndObject();
        continue;
      }
      out.BeginObject()
          .Key("successes").Integer(evaluation->successes)
          .Key("episodes").Integer(evaluation->episodes)
          .Key("trial").Integer(evaluation->trial)
          .Key("training_episodes").Integer(evaluation->training_episodes)
          .Key("update").NumberArray(evaluation->update)
          .EndObject();
    }
    out.Key("wall_seconds").Number(outcome.wall_seconds)
        .Key("call_seconds").Number(outcome.call_seconds)
        .Key("optimizer_seconds").Number(outcome.optimizer_seconds)
        .EndObject();
    std::cout << out.str() << "\n";
    return;
  }
  std::cout << "run " << outcome.run << ": " << ending << " (" << outcome.message << ")\n"
            << "  trials " << outcome.trials << ", training episodes " << outcome.training_episodes
            << ", episodes run now " << outcome.episodes_run << "\n"
            << "  base policy  " << Percent(outcome.base) << "\n"
            << "  incumbent    " << Percent(outcome.incumbent ? outcome.incumbent : outcome.base)
            << "\n"
            << "  held-out episodes: bopt-gmm evaluate --seed " << HeldOutSeed(plan.settings.seed)
            << " --episodes " << plan.settings.deep_eval_episodes << "\n"
            << "  wall time " << Format(outcome.wall_seconds, 4) << " s (this call "
            << Format(outcome.call_seconds, 4) << " s, optimiser "
            << Format(outcome.optimizer_seconds, 3) << " s)\n";
}

int Execute(Plan& plan, const std::optional<OptimizeRequest>& request_template) {
  Wiring w;
  ComponentGraph graph([](const ComponentFailure& failure) {
    std::cerr << "bopt-gmm: warning: stopping " << failure.component << ": " << failure.message
              << "\n";
  });
  AddComponents(graph, w, plan);
  graph.StartAll();
  std::optional<OptimizeOutcome> outcome;
  try {
    if (plan.resume) {
      outcome = w.use_case->Resume(plan.run, w.base.demonstrations);
    } else {
      OptimizeRequest request = *request_template;
      request.base_policy = w.base.gmm;
      request.demonstrations = w.base.demonstrations;
      outcome = w.use_case->Run(request);
    }
  } catch (const ExternalError& error) {
    w.progress.reset();
    // Failures during the run (a dead robot, a full disk, a busy database)
    // leave a resumable run; refusals at the start (locked, corrupt, newer
    // schema, read-only) do not need the hint.
    const auto* store_error = dynamic_cast<const TrialStoreError*>(&error);
    using Kind = TrialStoreError::Kind;
    const bool resumable = store_error == nullptr || store_error->kind() == Kind::kBusy ||
                           store_error->kind() == Kind::kFull || store_error->kind() == Kind::kIo;
    bool stored = false;
    try {
      stored = resumable && w.store && w.store->FindRun(plan.run).has_value();
    } catch (const ExternalError&) {
      // The store itself failing: the hint may still apply, but cannot be checked.
    }
    if (!stored) throw;
    throw ExternalError(std::string(error.what()) +
                        "; everything run so far is stored: after fixing the cause, continue "
                        "with `" + ResumeCommand(plan) + "`");
  }
  w.progress.reset();  // ends the live line before the summary
  PrintOutcome(plan, *outcome);
  if (outcome->ending == RunEnding::kInterrupted) {
    if (w.store->FindRun(plan.run)) {
      std::cerr << "bopt-gmm: interrupted; everything run so far is stored. Continue with:\n  "
                << ResumeCommand(plan) << "\n";
    } else {
      std::cerr << "bopt-gmm: interrupted before the run started; nothing was stored\n";
    }
    return InterruptedExitCode(*w.signals);
  }
  return kExitSuccess;
}

// A stored run's plan, read from its configuration (for resume-like use
// outside a run: export, evaluate).
Plan PlanOfStoredRun(const RunRecord& record, const std::string& db) {
  Plan plan;
  plan.db = db;
  plan.resume = true;
  plan.run = record.definition.name;
  PlanFromStoredRun(record, &plan);
  return plan;
}

}  // namespace

StoredPolicy LoadStoredPolicy(const std::string& db, const std::string& run,
                              std::optional<int> evaluation, LogLevel log_level) {
  const auto store = OpenSqliteTrialStore(
      {.path = db, .access = SqliteTrialStoreOptions::Access::kReadOnly});
  const std::optional<RunRecord> record = store->FindRun(run);
  if (!record) {
    std::string known;
    for (const RunRecord& r : store->ListRuns()) {
      known += (known.empty() ? "" : ", ") + r.definition.name;
    }
    throw ExternalError(db + ": no run named '" + run + "' (runs: " +
                        (known.empty() ? "none" : known) + ")");
  }
  const RunHistory history = store->LoadHistory(run);
  Plan plan = PlanOfStoredRun(*record, db);
  Logger log(std::cerr, log_level);
  MujocoEnvironmentConfig config;
  config.task = DefaultTaskParameters(plan.task);
  config.model_path = plan.model_path;
  const auto environments = MakeMujocoEnvironmentFactory(config);
  BasePolicy base;
  if (plan.settings.method == OptimizationMethod::kOnlineGmm) {
    base = MakeBasePolicy(plan, config, *environments, log);
  }
  StoredPolicy stored{.gmm = std::nullopt, .task = plan.task, .evaluation = 0, .description = ""};
  stored.evaluation = evaluation ? *evaluation : IncumbentEvaluation(history);
  try {
    stored.gmm = PolicyOfEvaluation(history, stored.evaluation, base.demonstrations,
                                    environments->info().control_period);
  } catch (const InvalidArgument& e) {
    throw UsageError(std::string("--evaluation: ") + e.what());
  }
  stored.description = db + ": run '" + run + "' evaluation " +
                       std::to_string(stored.evaluation) +
                       (stored.evaluation == 0 ? " (base policy)" : " (incumbent)");
  return stored;
}

int RunExport(int argc, char** argv) {
  return RunGuarded(kExportInfo.name, [&] {
    po::options_description options("Options");
    options.add_options()
        ("run", po::value<std::string>()->value_name("NAME")->required(), "the stored run")
        ("out", po::value<std::string>()->value_name("FILE")->required(), "policy JSON to write")
        ("db", po::value<std::string>()->value_name("FILE")->default_value("runs.db"),
         "SQLite database of runs (opened read-only)")
        ("evaluation", po::value<int>()->value_name("N"),
         "deep evaluation whose policy to export (default: the incumbent)");
    const Invocation in = Parse(kExportInfo, options, argc, argv);
    if (in.help_printed) return kExitSuccess;
    std::optional<int> evaluation;
    if (in.values.count("evaluation")) evaluation = Get<int>(in, "evaluation");
    const StoredPolicy stored = LoadStoredPolicy(Get<std::string>(in, "db"),
                                                 Get<std::string>(in, "run"), evaluation,
                                                 in.log_level);
    PolicyDocument document{.gmm = *stored.gmm, .fit = {}, .provenance = CommandProvenance(in)};
    document.provenance.demo_file = stored.description;
    const auto out = MakeJsonPolicyStore({.path = Get<std::string>(in, "out")});
    out->Save(document);
    std::cout << "wrote " << stored.description << " to " << out->Describe() << "\n";
    return kExitSuccess;
  });
}

int RunOptimize(int argc, char** argv) {
  return RunGuarded(kOptimizeInfo.name, [&] {
    const Invocation in = Parse(kOptimizeInfo, OptimizeOptions(), argc, argv);
    if (in.help_printed) return kExitSuccess;
    Plan plan = PlanFromFlags(in);
    OptimizeRequest request;
    request.run = plan.run;
    request.settings = plan.settings;
    request.extra = plan.Extra();
    request.software_version = std::string(SoftwareVersion());
    return Execute(plan, request);
  });
}

int RunResume(int argc, char** argv) {
  return RunGuarded(kResumeInfo.name, [&] {
    const Invocation in = Parse(kResumeInfo, ResumeOptions(), argc, argv);
    if (in.help_printed) return kExitSuccess;
    Plan plan;
    ReadRunOptions(in, &plan);
    plan.resume = true;
    plan.run = Get<std::string>(in, "run");
    // Resuming never creates a database: a mistyped path is an error.
    if (!std::filesystem::exists(plan.db)) {
      throw ExternalError(plan.db + ": no such database (resume continues a run stored there; "
                          "start one with `bopt-gmm optimize`)");
    }
    return Execute(plan, std::nullopt);
  });
}

int RunGraph(int argc, char** argv) {
  return RunGuarded(kGraphInfo.name, [&] {
    const Invocation in = Parse(kGraphInfo, OptimizeOptions(), argc, argv);
    if (in.help_printed) return kExitSuccess;
    Plan plan = PlanFromFlags(in);
    Wiring w;
    ComponentGraph graph;
    AddComponents(graph, w, plan);
    graph.WriteDot(std::cout);
    return kExitSuccess;
  });
}

}  // namespace boptgmm::cli
