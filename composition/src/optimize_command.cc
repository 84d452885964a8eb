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
#include "boptgmm/infrastructure/atomic_file.h"
#include "boptgmm/infrastructure/clocks.h"
#include "component_graph.h"
#include "boptgmm/infrastructure/progress.h"
#include "boptgmm/infrastructure/signals.h"
#include "boptgmm/infrastructure/terminal_operator.h"
#include "cli.h"
#include "optimize_commands.h"
#include "optimize_plan.h"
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

// The running components. Each start action fills one member; each stop
// action releases it, so the graph's reverse order is the release order.
struct Wiring {
  std::unique_ptr<Logger> log;
  std::unique_ptr<SignalStopRequest> signals;
  std::unique_ptr<SystemClock> clock;
  std::unique_ptr<TrialStore> store;
  MujocoEnvironmentConfig environment_config;
  std::unique_ptr<EnvironmentFactory> environments;
  // The simulation on its own joint, for recording demonstrations when the
  // episodes' one runs past its threshold for a sensor (else null).
  std::unique_ptr<EnvironmentFactory> demo_environments;
  std::unique_ptr<SuccessSensorFactory> sensors;
  std::unique_ptr<ThreadPoolExecutor> executor;
  std::unique_ptr<ConsoleProgress> progress;
  std::unique_ptr<TerminalOperator> cell_operator;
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
  graph.Add("trial-store:sqlite", {"logger", "clock"},
            [&] {
              w.store = OpenSqliteTrialStore({.path = plan.db,
                                              .access = SqliteTrialStoreOptions::Access::kReadWrite,
                                              .create = !plan.resume,
                                              .synchronous = plan.synchronous,
                                              .clock = w.clock.get()});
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
  const std::string environment = EnvironmentComponent(plan.robot);
  graph.Add(environment, {"logger", "trial-store:sqlite"},
            [&] {
              w.environment_config.task = DefaultTaskParameters(plan.task);
              w.environment_config.model_path = plan.model_path;
              // With a sensor the simulation runs past its joint's threshold:
              // the sensor decides, as on a real cell. Demonstrations are
              // still recorded on the joint, so the base policy is the same.
              MujocoEnvironmentConfig episodes = w.environment_config;
              episodes.end_on_success = !plan.sensor.enabled();
              w.environments = MakeEnvironmentFactory(plan.robot, episodes);
              if (plan.sensor.enabled() && plan.robot.kind == RobotChoice::Kind::kMujoco) {
                w.demo_environments = MakeEnvironmentFactory(plan.robot, w.environment_config);
              }
            },
            [&] {
              w.demo_environments.reset();
              w.environments.reset();
            });
  const std::string sensor = SensorComponent(plan.sensor);
  if (!sensor.empty()) {
    graph.Add(sensor, {"logger", environment},
              [&] { w.sensors = MakeSensorFactory(plan.sensor, w.environment_config); },
              [&] { w.sensors.reset(); });
  }
  graph.Add("thread-pool", {}, [&] { w.executor = std::make_unique<ThreadPoolExecutor>(plan.threads); },
            [&] { w.executor.reset(); });
  graph.Add("base-policy", {"logger", environment},
            [&] {
              if (plan.NeedsDemonstrations() || !plan.resume) {
                w.base = MakeBasePolicy(plan, w.environment_config,
                                        w.demo_environments ? *w.demo_environments : *w.environments,
                                        *w.log);
              }
            },
            [&] { w.base = {}; });
  graph.Add("progress", {"logger"},
            [&] {
              w.progress = std::make_unique<ConsoleProgress>(
                  std::cerr, ConsoleProgressOptions{.interactive = isatty(STDERR_FILENO) == 1});
            },
            [&] { w.progress.reset(); });
  graph.Add("cell-operator:terminal", {"logger"},
            [&] {
              w.cell_operator = std::make_unique<TerminalOperator>(
                  std::cin, std::cerr, TerminalOperatorOptions{.on_fault = plan.robot.on_fault});
            },
            [&] { w.cell_operator.reset(); });
  std::vector<std::string> optimize_needs = {"trial-store:sqlite", environment, "thread-pool",
                                             "clock", "signal-handler", "progress", "base-policy",
                                             "cell-operator:terminal"};
  if (!sensor.empty()) optimize_needs.push_back(sensor);
  graph.Add("optimize", optimize_needs,
            [&] {
              w.use_case = std::make_unique<OptimizeRun>(
                  OptimizePorts{*w.store, *w.environments, *w.executor, *w.clock, *w.signals,
                                *w.progress, w.cell_operator.get(), w.sensors.get()});
            },
            [&] { w.use_case.reset(); });
}

// The command that continues this run as it ran: on the same robot, judged
// by the same sensor (run options are not stored with the run).
std::string ResumeCommand(const Plan& plan) {
  return "bopt-gmm resume --db " + ShellQuote(plan.db) + " --run " + plan.run + plan.run_flags;
}

void PrintOutcome(const Plan& plan, const OptimizeSummary& outcome) {
  const char* ending = ToString(outcome.ending);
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
        .Key("episodes_run").Integer(outcome.episodes_run)
        .Key("episodes_aborted").Integer(outcome.episodes_aborted);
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
  std::cout << outcome.Report();
}

int Execute(Plan& plan, const std::optional<OptimizeRequest>& request_template) {
  Wiring w;
  ComponentGraph graph([](const ComponentFailure& failure) {
    std::cerr << "bopt-gmm: warning: stopping " << failure.component << ": " << failure.message
              << "\n";
  });
  AddComponents(graph, w, plan);
  graph.StartAll();
  std::optional<OptimizeSummary> outcome;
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
  const std::unique_ptr<TrialStoreReader> store = OpenSqliteTrialStoreReader(db);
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
    // Refused before the (slow) load: the policy must not replace the database.
    CheckOutputTarget("--out", Get<std::string>(in, "out"), {{"--db", Get<std::string>(in, "db")}});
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
