#include "boptgmm/application/episodes.h"

#include <cmath>
#include <exception>
#include <limits>
#include <sstream>
#include <utility>

#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/random.h"

namespace boptgmm {

std::string_view ToString(EpisodeStatus status) {
  switch (status) {
    case EpisodeStatus::kRunning: return "running";
    case EpisodeStatus::kSuccess: return "success";
    case EpisodeStatus::kHorizon: return "horizon";
    case EpisodeStatus::kLeftWorkspace: return "left_workspace";
    case EpisodeStatus::kSimulationError: return "simulation_error";
    case EpisodeStatus::kAborted: return "aborted";
  }
  return "unknown";
}

namespace {

// A number as a person reads it in a message ("2", "0.15").
std::string Number(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

GmrPolicy CheckedThreeDimensional(GmrPolicy policy) {
  if (policy.state_dim() != 3) {
    throw InvalidArgument("GmrController: the policy's state dimension is " +
                          std::to_string(policy.state_dim()) +
                          ", but an environment's state (p_object_ee) has 3");
  }
  return policy;
}

}  // namespace

GmrController::GmrController(GmrPolicy policy)
    : policy_(CheckedThreeDimensional(std::move(policy))),
      workspace_(policy_.MakeWorkspace()),
      state_(Eigen::VectorXd::Zero(3)),
      velocity_(Eigen::VectorXd::Zero(3)) {}

void GmrController::DoBegin(std::uint64_t /*episode_seed*/, const Observation& /*initial*/) {}

Eigen::Vector3d GmrController::DoCommand(const Observation& observation) noexcept {
  state_ = observation.p_object_ee;
  // A non-finite state gives kInvalidInput and a zero velocity; the
  // environment will already have reported the divergence that caused it.
  (void)policy_.Evaluate(state_, workspace_, velocity_);
  return velocity_;
}

EpisodeOutcome RunEpisode(Environment& environment, EpisodeController& controller,
                          std::uint64_t seed, const EpisodeOptions& options) {
  EpisodeOutcome outcome;
  outcome.seed = seed;
  const int horizon = environment.info().horizon;
  if (options.record_trajectory) outcome.trajectory.reserve(static_cast<std::size_t>(horizon) + 2);

  SuccessSensor* const sensor = options.sensor;
  // What the sensor's verdict needs, read before the loop.
  double threshold = 0.0;
  double stop_at = 0.0;  // the threshold plus the stop margin
  double grace_seconds = 0.0;
  int sample_every = 1;
  if (sensor != nullptr) {
    const SuccessSensorInfo& info = sensor->info();
    std::string why;
    if (!info.IsValid(&why)) {
      throw InvalidArgument("RunEpisode: success sensor '" + info.name +
                            "': invalid SuccessSensorInfo: " + why);
    }
    threshold = info.success_threshold;
    stop_at = threshold + info.stop_margin;
    grace_seconds = info.grace_period.count();
    sample_every = info.sample_every_steps;
  }

  Observation observation = environment.Reset(seed);
  // Observation time and progress of the latest valid measurement.
  double last_valid_time = 0.0;
  double last_valid_progress = std::numeric_limits<double>::quiet_NaN();
  if (sensor != nullptr) {
    const SuccessMeasurement start = sensor->Start(seed, observation);
    if (!start.valid) {
      // The episode cannot be judged: nothing moves.
      if (options.record_trajectory) outcome.trajectory.push_back({observation, Eigen::Vector3d::Zero()});
      outcome.reason = EpisodeStatus::kAborted;
      outcome.final_progress = observation.object_joint;
      outcome.message = "success sensor: " + sensor->Explain(start) + " at the start";
      return outcome;
    }
    last_valid_progress = start.progress;
  }
  controller.Begin(seed, observation);
  EpisodeStatus status = EpisodeStatus::kRunning;
  int steps = 0;
  // Whether the sensor ended the loop: it measured success, or it lost the
  // tags for longer than the grace period (`lost` says how).
  bool sensor_reached = false;
  bool sensor_lost = false;
  SuccessMeasurement lost;
  while (status == EpisodeStatus::kRunning) {
    if (steps > horizon) {  // an environment that ignores its own horizon
      status = EpisodeStatus::kHorizon;
      break;
    }
    if (options.halt_on != nullptr && options.halt_on->requested()) environment.Halt();
    const Eigen::Vector3d command = controller.Command(observation);
    if (options.record_trajectory) outcome.trajectory.push_back({observation, command});
    const StepResult result = environment.Step(command);
    observation = result.observation;
    status = result.status;
    ++steps;
    if (sensor != nullptr && status == EpisodeStatus::kRunning && steps % sample_every == 0) {
      const SuccessMeasurement sample = sensor->Sample(observation);
      const double now = observation.time.count();
      if (sample.valid) {
        last_valid_time = now;
        last_valid_progress = sample.progress;
        if (sample.progress >= stop_at) {
          environment.Halt();  // a robot stops at once; Finish measures the scene as it stands
          sensor_reached = true;
          break;
        }
      } else if (now - last_valid_time > grace_seconds) {
        environment.Halt();
        sensor_lost = true;
        lost = sample;
        break;
      }
    }
  }
  if (options.record_trajectory) outcome.trajectory.push_back({observation, Eigen::Vector3d::Zero()});
  outcome.reason = status;
  outcome.steps = steps;
  outcome.final_progress = observation.object_joint;
  if (status == EpisodeStatus::kSimulationError || status == EpisodeStatus::kAborted) {
    outcome.message = environment.FailureMessage();
  }
  if (sensor == nullptr) return outcome;

  // The sensor's verdict (messages are made only now, after the loop).
  if (sensor_lost) {
    outcome.reason = EpisodeStatus::kAborted;
    outcome.measured_progress = last_valid_progress;
    outcome.message = "success sensor: " + sensor->Explain(lost) + " for more than " +
                      Number(grace_seconds) + " s";
    return outcome;
  }
  if (status == EpisodeStatus::kSimulationError) return outcome;
  if (status == EpisodeStatus::kAborted) {
    outcome.measured_progress = last_valid_progress;
    return outcome;
  }
  const SuccessMeasurement finish = sensor->Finish(observation);
  if (!finish.valid) {
    outcome.reason = EpisodeStatus::kAborted;
    outcome.measured_progress = last_valid_progress;
    outcome.message = "success sensor: " + sensor->Explain(finish) + " at the end";
    return outcome;
  }
  outcome.measured_progress = finish.progress;
  if (finish.progress >= threshold) {
    outcome.reason = EpisodeStatus::kSuccess;
    return outcome;
  }
  const std::string measured = Number(finish.progress) + " < " + Number(threshold) + " " +
                               sensor->info().progress_unit;
  if (status == EpisodeStatus::kSuccess) {
    outcome.reason = EpisodeStatus::kHorizon;
    outcome.message = "the environment reported success; the success sensor measured " + measured;
  } else if (sensor_reached) {
    outcome.reason = EpisodeStatus::kHorizon;
    outcome.message = "the success sensor measured success while the episode ran, but " +
                      measured + " at the end";
  }
  return outcome;
}

std::vector<EpisodeOutcome> RunEpisodes(const EnvironmentFactory& environments,
                                        const ControllerFactory& controllers,
                                        const std::vector<std::uint64_t>& seeds,
                                        ParallelExecutor& executor,
                                        const EpisodeOptions& options,
                                        const SuccessSensorFactory* sensors) {
  if (options.sensor != nullptr) {
    throw InvalidArgument(
        "RunEpisodes: options.sensor is set, but one sensor cannot serve several workers; pass a "
        "SuccessSensorFactory instead");
  }
  const int workers = executor.num_workers();
  // Made lazily by the worker that uses them, so environments are built in
  // parallel; a worker only ever touches its own slot.
  std::vector<std::unique_ptr<Environment>> worker_environments(static_cast<std::size_t>(workers));
  std::vector<std::unique_ptr<EpisodeController>> worker_controllers(
      static_cast<std::size_t>(workers));
  std::vector<std::unique_ptr<SuccessSensor>> worker_sensors(static_cast<std::size_t>(workers));
  std::vector<EpisodeOutcome> outcomes(seeds.size());
  executor.ForEach(static_cast<int>(seeds.size()), [&](int index, int worker) {
    auto& environment = worker_environments[static_cast<std::size_t>(worker)];
    auto& controller = worker_controllers[static_cast<std::size_t>(worker)];
    auto& sensor = worker_sensors[static_cast<std::size_t>(worker)];
    if (!environment) environment = environments.Create(worker);
    if (!controller) controller = controllers();
    if (sensors != nullptr && !sensor) sensor = sensors->Create(worker);
    EpisodeOptions episode_options = options;
    episode_options.sensor = sensor.get();
    EpisodeOutcome& outcome = outcomes[static_cast<std::size_t>(index)];
    outcome = RunEpisode(*environment, *controller, seeds[static_cast<std::size_t>(index)],
                         episode_options);
    // A sensor that could not see (or a halted episode) starts afresh: a
    // live camera is reopened.
    if (outcome.reason == EpisodeStatus::kAborted) sensor.reset();
  });
  return outcomes;
}

std::vector<EpisodeOutcome> RecordSuccessfulEpisodes(Environment& environment,
                                                     EpisodeController& controller, int count,
                                                     std::uint64_t seed, int* attempts) {
  if (count < 1) {
    throw InvalidArgument("RecordSuccessfulEpisodes: count = " + std::to_string(count) + " < 1");
  }
  std::vector<EpisodeOutcome> recorded;
  int attempt = 0;
  for (; attempt < 3 * count && static_cast<int>(recorded.size()) < count; ++attempt) {
    EpisodeOutcome outcome = RunEpisode(environment, controller,
                                        DeriveSeed(seed, static_cast<std::uint64_t>(attempt)),
                                        {.record_trajectory = true});
    if (outcome.success()) recorded.push_back(std::move(outcome));
  }
  if (attempts != nullptr) *attempts = attempt;
  if (static_cast<int>(recorded.size()) < count) {
    throw ExternalError("only " + std::to_string(recorded.size()) + " of " +
                        std::to_string(count) + " demonstrations of " + environment.info().name +
                        " succeeded in " + std::to_string(attempt) + " attempts");
  }
  return recorded;
}

std::vector<std::uint64_t> EpisodeSeeds(std::uint64_t run_seed, int count) {
  if (count < 0) throw InvalidArgument("EpisodeSeeds: count = " + std::to_string(count) + " < 0");
  std::vector<std::uint64_t> seeds(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    seeds[static_cast<std::size_t>(i)] = DeriveSeed(run_seed, static_cast<std::uint64_t>(i));
  }
  return seeds;
}

ProportionInterval WilsonInterval(int successes, int trials, double z) {
  if (trials < 0 || successes < 0 || successes > trials || !(z > 0.0)) {
    std::ostringstream message;
    message << "WilsonInterval: need 0 <= successes <= trials and z > 0, got successes = "
            << successes << ", trials = " << trials << ", z = " << z;
    throw InvalidArgument(message.str());
  }
  if (trials == 0) return {0.0, 1.0};
  const double n = trials;
  const double p = successes / n;
  const double z2 = z * z;
  const double centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
  const double half = z * std::sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n)) / (1.0 + z2 / n);
  // Exact 0 and 1 at the extremes, where rounding could leave 1e-17 outside.
  ProportionInterval interval{centre - half, centre + half};
  if (successes == 0) interval.low = 0.0;
  if (successes == trials) interval.high = 1.0;
  return interval;
}

EvaluationSummary Summarise(std::vector<EpisodeOutcome> outcomes) {
  EvaluationSummary summary;
  double total_steps = 0.0;
  for (const EpisodeOutcome& outcome : outcomes) {
    ++summary.reasons[std::string(ToString(outcome.reason))];
    if (outcome.reason == EpisodeStatus::kAborted) {
      ++summary.aborted;
      continue;
    }
    ++summary.episodes;
    if (outcome.success()) ++summary.successes;
    if (outcome.reason == EpisodeStatus::kSimulationError) ++summary.simulation_errors;
    if (std::isfinite(outcome.measured_progress)) ++summary.sensed;
    total_steps += outcome.steps;
  }
  if (summary.episodes > 0) {
    summary.success_rate = static_cast<double>(summary.successes) / summary.episodes;
    summary.mean_steps = total_steps / summary.episodes;
  }
  summary.interval = WilsonInterval(summary.successes, summary.episodes);
  summary.outcomes = std::move(outcomes);
  return summary;
}

std::string EvaluationSummary::Report() const {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(1);
  out << successes << "/" << episodes << " episodes succeeded (" << 100.0 * success_rate
      << " %, 95 % CI " << 100.0 * interval.low << "–" << 100.0 * interval.high
      << " %), mean length " << mean_steps << " steps; reasons:";
  for (const auto& [name, count] : reasons) out << " " << name << " " << count;
  if (aborted > 0) out << " (" << aborted << " aborted, not counted)";
  if (sensed > 0) out << "; " << sensed << " judged by the success sensor";
  return out.str();
}

EvaluationSummary EvaluatePolicy(const GmrPolicy& policy, const EnvironmentFactory& environments,
                                 const std::vector<std::uint64_t>& seeds,
                                 ParallelExecutor& executor, const EpisodeOptions& options,
                                 const SuccessSensorFactory* sensors) {
  GmrController check(policy);  // fail on a wrong dimension before starting workers
  (void)check;
  const ControllerFactory controllers = [&policy] {
    return std::make_unique<GmrController>(policy);
  };
  return Summarise(RunEpisodes(environments, controllers, seeds, executor, options, sensors));
}

}  // namespace boptgmm
