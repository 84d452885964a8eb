// bopt-gmm evaluate: a policy's success rate on a simulated task.

#include <algorithm>
#include <cmath>
#include <iostream>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "boptgmm/adapters/files/policy_json.h"
#include "boptgmm/adapters/mujoco/episode_csv.h"
#include "boptgmm/adapters/mujoco/mujoco_tasks.h"
#include "boptgmm/application/episodes.h"
#include "boptgmm/application/sensor_agreement.h"
#include "boptgmm/infrastructure/atomic_file.h"
#include "cli.h"
#include "optimize_commands.h"
#include "robot_options.h"
#include "sensor_options.h"
#include "boptgmm/infrastructure/thread_pool_executor.h"
#include "simulation_commands.h"

namespace boptgmm::cli {
namespace {

const CommandInfo kInfo{
    .name = "evaluate",
    .synopsis = "--task T --policy FILE [--episodes N] [--seed S] [--threads M] [options]\n"
                "       --run NAME [--db FILE] [--evaluation N] [--episodes N] [--seed S] [options]",
    .summary =
        "Runs the policy (GMR in the object frame) on N randomised episodes of a simulated\n"
        "task (hatch, drawer, door) and prints the success rate with a Wilson 95 % interval,\n"
        "the mean episode length and the end reasons. Episode i uses seed DeriveSeed(S, i), so\n"
        "the result is the same for every thread count. With --run, the policy is a stored\n"
        "run's incumbent (or its deep evaluation N) on the run's task, on fresh episodes.",
};

po::options_description Options() {
  po::options_description options("Options");
  options.add_options()
      ("task", po::value<std::string>()->value_name("T"), "hatch, drawer or door")
      ("policy", po::value<std::string>()->value_name("FILE"), "policy JSON")
      ("run", po::value<std::string>()->value_name("NAME"),
       "evaluate this stored run's incumbent instead of --policy")
      ("db", po::value<std::string>()->value_name("FILE")->default_value("runs.db"),
       "SQLite database of --run (opened read-only)")
      ("evaluation", po::value<int>()->value_name("N"),
       "with --run: the policy of deep evaluation N (0: base) instead of the incumbent")
      ("episodes", po::value<int>()->value_name("N")->default_value(200), "episodes to run")
      ("seed", po::value<std::string>()->value_name("S")->default_value("0"), "run seed")
      ("threads", po::value<int>()->value_name("M")->default_value(0),
       "worker threads (0: one per core)")
      ("trajectories", po::value<std::string>()->value_name("FILE"),
       "CSV to record every step of every episode")
      ("model", po::value<std::string>()->value_name("FILE"),
       "MJCF model to load instead of the shipped one")
      ("format", po::value<std::string>()->value_name("FMT")->default_value("text"),
       "text or json");
  AddRobotOptions(options, /*with_operator=*/false);
  AddSensorOptions(options);
  return options;
}

}  // namespace

int RunEvaluate(int argc, char** argv) {
  return RunGuarded(kInfo.name, [&] {
    const Invocation in = Parse(kInfo, Options(), argc, argv);
    if (in.help_printed) return kExitSuccess;
    Logger log(std::cerr, in.log_level);
    const int episodes = Get<int>(in, "episodes");
    if (episodes < 1) throw UsageError("--episodes must be >= 1, got " + std::to_string(episodes));
    int threads = Get<int>(in, "threads");
    if (const std::string error = ThreadPoolWorkersError(threads); !error.empty()) {
      throw UsageError("--threads " + error);
    }
    const RobotChoice robot = ReadRobotOptions(in);
    const SensorChoice sensor = ReadSensorOptions(in);
    if (robot.Cells() > 0) threads = robot.Cells();  // one worker per robot cell
    threads = SensorWorkers(sensor, threads, robot.Cells());
    const std::uint64_t seed = ParseSeed(Get<std::string>(in, "seed"), "--seed");
    const bool json = IsJsonFormat(Get<std::string>(in, "format"));

    const bool stored_run = in.values.count("run") > 0;
    if (stored_run == (in.values.count("policy") > 0)) {
      throw UsageError("give either --policy FILE (with --task) or --run NAME");
    }
    // The trajectories come after every episode: refuse a bad target first.
    const bool record = in.values.count("trajectories") > 0;
    if (record) {
      std::vector<ProtectedInput> inputs;
      if (stored_run) {
        inputs.push_back({"--db", Get<std::string>(in, "db")});
      } else {
        inputs.push_back({"--policy", Get<std::string>(in, "policy")});
      }
      if (in.values.count("model")) inputs.push_back({"--model", Get<std::string>(in, "model")});
      CheckOutputTarget("--trajectories", Get<std::string>(in, "trajectories"), inputs);
    }
    std::optional<StoredPolicy> stored;
    std::string task_name;
    if (stored_run) {
      std::optional<int> evaluation;
      if (in.values.count("evaluation")) evaluation = Get<int>(in, "evaluation");
      stored = LoadStoredPolicy(Get<std::string>(in, "db"), Get<std::string>(in, "run"),
                                evaluation, in.log_level);
      task_name = stored->task;
      if (in.values.count("task") && Get<std::string>(in, "task") != task_name) {
        throw UsageError("--task " + Get<std::string>(in, "task") + " differs from the task of run '" +
                         Get<std::string>(in, "run") + "', " + task_name);
      }
    } else {
      if (!in.values.count("task")) throw UsageError("--task is required with --policy");
      task_name = Get<std::string>(in, "task");
    }
    MujocoEnvironmentConfig config;
    try {
      config.task = DefaultTaskParameters(task_name);
    } catch (const InvalidArgument& e) {
      throw UsageError(std::string("--task: ") + e.what());
    }
    if (in.values.count("model")) config.model_path = Get<std::string>(in, "model");
    const GmrPolicy policy(stored ? *stored->gmm
                                  : MakeJsonPolicyStore({.path = Get<std::string>(in, "policy")})
                                        ->Load()
                                        .gmm);
    // With a sensor the simulation runs past its joint's threshold: the
    // sensor decides, as on a real cell.
    MujocoEnvironmentConfig episodes_config = config;
    episodes_config.end_on_success = !sensor.enabled();
    const auto factory = MakeEnvironmentFactory(robot, episodes_config);
    const auto sensors = MakeSensorFactory(sensor, config);
    ThreadPoolExecutor executor(threads);

    const EvaluationSummary summary =
        EvaluatePolicy(policy, *factory, EpisodeSeeds(seed, episodes), executor,
                       {.record_trajectory = record}, sensors.get());
    if (record) WriteTrajectoryCsv(Get<std::string>(in, "trajectories"), summary.outcomes);
    if (summary.simulation_errors > 0) {
      log.Warning(std::to_string(summary.simulation_errors) +
                  " episode(s) ended with a simulation error (not a policy failure); first: " +
                  [&] {
                    for (const EpisodeOutcome& o : summary.outcomes) {
                      if (!o.message.empty()) return o.message;
                    }
                    return std::string("?");
                  }());
    }

    // Aborted episodes are not counted; say which and why, so a lab can look
    // at the scene (a tag hidden by the arm, a camera that stalled).
    std::vector<std::pair<std::size_t, const EpisodeOutcome*>> aborted;
    for (std::size_t i = 0; i < summary.outcomes.size(); ++i) {
      if (summary.outcomes[i].reason == EpisodeStatus::kAborted) {
        aborted.emplace_back(i, &summary.outcomes[i]);
      }
    }
    for (const auto& [index, outcome] : aborted) {
      log.Warning("episode " + std::to_string(index) + " (seed " + std::to_string(outcome->seed) +
                  ") aborted after " + std::to_string(outcome->steps) + " steps, not counted: " +
                  (outcome->message.empty() ? std::string("no reason given") : outcome->message));
    }

    if (summary.episodes == 0 && !aborted.empty()) {
      throw ExternalError("all " + std::to_string(aborted.size()) +
                          " episode(s) were aborted, none was judged; first: " +
                          (aborted.front().second->message.empty() ? std::string("no reason given")
                                                                   : aborted.front().second->message));
    }

    // The sensor's verdicts against the environment's own joint: the
    // simulation's (or a simulated robot's) ground truth.
    const SensorAgreement agreement = CompareWithJoint(summary, config.task.success_threshold);
    const std::string unit = sensors ? sensors->info().progress_unit : "";
    if (json) {
      JsonOut out;
      out.BeginObject()
          .Key("task").String(config.task.name)
          .Key("episodes").Integer(summary.episodes)
          .Key("successes").Integer(summary.successes)
          .Key("success_rate").Number(summary.success_rate)
          .Key("ci_low").Number(summary.interval.low)
          .Key("ci_high").Number(summary.interval.high)
          .Key("mean_steps").Number(summary.mean_steps)
          .Key("reasons").BeginObject();
      for (const auto& [name, n] : summary.reasons) out.Key(name).Integer(n);
      out.EndObject();
      out.Key("aborted_episodes").BeginArray();
      for (const auto& [index, outcome] : aborted) {
        out.BeginObject()
            .Key("index").Integer(static_cast<long long>(index))
            .Key("seed").String(std::to_string(outcome->seed))
            .Key("steps").Integer(outcome->steps)
            .Key("message").String(outcome->message)
            .EndObject();
      }
      out.EndArray();
      if (sensors) {
        out.Key("sensor").BeginObject()
            .Key("name").String(sensors->info().name)
            .Key("unit").String(unit)
            .Key("aborted").Integer(summary.aborted)
            .Key("judged").Integer(agreement.judged)
            .Key("without_joint").Integer(agreement.without_joint)
            .Key("compared_with_joint").Integer(agreement.compared)
            .Key("agree_with_joint").Integer(agreement.agree)
            .Key("false_successes").Integer(agreement.false_successes)
            .Key("missed_successes").Integer(agreement.missed_successes)
            .Key("error_median").Number(agreement.ErrorMedian())
            .Key("abs_error_p95").Number(agreement.AbsErrorQuantile(0.95))
            .Key("abs_error_max").Number(agreement.AbsErrorQuantile(1.0))
            .Key("disagreements").BeginArray();
        for (const std::size_t i : agreement.disagreements) {
          const EpisodeOutcome& outcome = summary.outcomes[i];
          out.BeginObject()
              .Key("index").Integer(static_cast<long long>(i))
              .Key("seed").String(std::to_string(outcome.seed))
              .Key("sensor_success").Bool(outcome.success())
              .Key("measured_progress").Number(outcome.measured_progress)
              .Key("joint_progress").Number(outcome.final_progress)
              .EndObject();
        }
        out.EndArray().EndObject();
      }
      out.EndObject();
      std::cout << out.str() << "\n";
    } else {
      std::cout << config.task.name << ": " << summary.Report() << "\n";
      if (sensors) {
        std::cout << "sensor " << sensors->info().name << ": judged " << agreement.judged
                  << " episodes (" << summary.aborted << " aborted attempts)";
        if (agreement.compared == 0 && agreement.judged > 0) {
          // A real robot without a joint reading: nothing to compare with.
          std::cout << "; the robot reported no joint progress, so the verdicts are not compared\n";
        } else {
          std::cout << "; the verdict agrees with the environment's joint on " << agreement.agree << " of "
                    << agreement.compared << " ("
                    << Format(agreement.compared > 0 ? 100.0 * agreement.agree / agreement.compared : 0.0)
                    << " %), false successes " << agreement.false_successes << ", missed "
                    << agreement.missed_successes;
          if (agreement.without_joint > 0) {
            std::cout << "; " << agreement.without_joint << " without a joint reading not compared";
          }
          std::cout << "\n  progress error (measured - joint): median " << Format(agreement.ErrorMedian()) << " "
                    << unit << ", 95 % within " << Format(agreement.AbsErrorQuantile(0.95)) << " " << unit
                    << ", max " << Format(agreement.AbsErrorQuantile(1.0)) << " " << unit << "\n";
        }
        for (const std::size_t i : agreement.disagreements) {
          const EpisodeOutcome& outcome = summary.outcomes[i];
          std::cout << "  episode " << i << " (seed " << outcome.seed << "): the sensor says "
                    << (outcome.success() ? "success" : "failure") << " at " << Format(outcome.measured_progress)
                    << " " << unit << ", the joint ended at " << Format(outcome.final_progress) << " " << unit
                    << " (threshold " << Format(config.task.success_threshold) << ")\n";
        }
      }
    }
    return kExitSuccess;
  });
}

}  // namespace boptgmm::cli
