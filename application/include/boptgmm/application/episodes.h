#pragma once
/// @file
/// Use-cases that execute skills: one episode, many episodes in parallel, and
/// the evaluation of a GMR policy by its success rate.

#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "boptgmm/application/ports/environment.h"
#include "boptgmm/application/ports/episode_controller.h"
#include "boptgmm/application/ports/parallel_executor.h"
#include "boptgmm/application/ports/run_events.h"
#include "boptgmm/application/ports/success_sensor.h"
#include "boptgmm/domain/gmr.h"

namespace boptgmm {

/// Executes a GMR policy: the command is ṡ = f(s) at s = p_object_ee.
/// Deterministic and stateless between steps; allocates only in the
/// constructor.
class GmrController final : public EpisodeController {
 public:
  /// @throws InvalidArgument when the policy's state dimension is not 3.
  explicit GmrController(GmrPolicy policy);

 private:
  void DoBegin(std::uint64_t episode_seed, const Observation& initial) override;
  Eigen::Vector3d DoCommand(const Observation& observation) noexcept override;

  GmrPolicy policy_;
  GmrWorkspace workspace_;
  Eigen::VectorXd state_;
  Eigen::VectorXd velocity_;
};

/// One recorded control period: what was seen, then what was commanded.
struct EpisodeStep {
  Observation observation;
  /// The command issued after seeing `observation` (m/s, object frame).
  Eigen::Vector3d command = Eigen::Vector3d::Zero();
};

/// How one episode ended.
struct EpisodeOutcome {
  std::uint64_t seed = 0;
  /// The final status; never kRunning.
  EpisodeStatus reason = EpisodeStatus::kHorizon;
  bool success() const { return reason == EpisodeStatus::kSuccess; }
  /// Control steps taken.
  int steps = 0;
  /// The environment's own progress joint at the end (m or rad), whether or
  /// not a success sensor judged the episode.
  double final_progress = 0.0;
  /// The success sensor's progress (its unit) that judged the episode:
  /// Finish's measurement. For a kAborted episode, the latest valid
  /// measurement of Start, Sample or Finish (what the sensor last saw). NaN
  /// without a sensor, when it measured nothing valid, and after a
  /// kSimulationError (which the sensor does not judge).
  double measured_progress = std::numeric_limits<double>::quiet_NaN();
  /// Environment::FailureMessage() for kSimulationError and kAborted, or why
  /// the success sensor aborted the episode ("success sensor: …") or
  /// overruled the environment's success; else empty.
  std::string message;
  /// Every step when recording was asked for (initial observation first, the
  /// final observation last with a zero command), else empty.
  std::vector<EpisodeStep> trajectory;
};

/// Options of RunEpisode.
struct EpisodeOptions {
  /// Keep every step in EpisodeOutcome::trajectory (reserved up front, so the
  /// control loop still does not allocate).
  bool record_trajectory = false;
  /// When set: once it is requested, the running episode is halted
  /// (Environment::Halt) and ends as kAborted. For real robots, which must
  /// not finish an episode after Ctrl-C.
  const StopRequest* halt_on = nullptr;
  /// When set: the success sensor that judges the episode instead of the
  /// environment (see RunEpisode). Used by one episode at a time.
  SuccessSensor* sensor = nullptr;
};

/// Resets `environment` with `seed`, then alternates controller and
/// environment until the episode ends (the environment enforces its horizon;
/// as a guard the loop also stops after horizon + 1 steps, reporting
/// kHorizon).
///
/// With `options.sensor` (threshold T, stop margin M, grace period G and
/// sampling interval k from its info()):
///  1. After the reset, sensor.Start: not valid → kAborted at 0 steps
///     ("success sensor: <Explain> at the start").
///  2. After every k-th step (counted from 1) that leaves the episode
///     running, sensor.Sample: valid with progress ≥ T + M →
///     environment.Halt() and the episode stops there; not valid for more than G seconds of
///     observation time since the last valid measurement (Start's at time 0
///     to begin with) → environment.Halt() and kAborted ("success sensor:
///     <Explain> for more than G s").
///  3. Unless the environment ended the episode with kSimulationError or
///     kAborted (then its reason stands), sensor.Finish on the last
///     observation: not valid → kAborted ("… at the end"); progress ≥ T →
///     kSuccess; else the environment's reason, or kHorizon when it reported
///     kSuccess ("the environment reported success; the success sensor
///     measured X < T unit") or the sensor's own early stop did not hold.
/// The control loop allocates nothing (messages are made after it), with or
/// without a sensor.
/// @throws whatever Environment::Reset throws (ExternalError subclasses),
///         and SensorUnavailable from the sensor's Start or Finish.
/// @throws InvalidArgument when the sensor's info() is not valid
///         (SuccessSensorInfo::IsValid), before the reset.
EpisodeOutcome RunEpisode(Environment& environment, EpisodeController& controller,
                          std::uint64_t seed, const EpisodeOptions& options = {});

/// Makes one controller per worker.
using ControllerFactory = std::function<std::unique_ptr<EpisodeController>()>;

/// Runs one episode per seed on `executor`'s workers, each worker with its own
/// environment (from `environments`) and controller (from `controllers`),
/// and, when `sensors` is given, its own success sensor (Create(worker),
/// made with the environment; remade after an aborted episode) that judges
/// its episodes. Outcomes are in seed order and depend only on the seeds,
/// not on the number of workers or the scheduling.
/// @throws InvalidArgument when options.sensor is set (one sensor cannot
///         serve several workers: pass a factory).
/// @throws ExternalError when an environment cannot be made or reset, or a
///         sensor cannot be made, started or finished (SensorUnavailable).
std::vector<EpisodeOutcome> RunEpisodes(const EnvironmentFactory& environments,
                                        const ControllerFactory& controllers,
                                        const std::vector<std::uint64_t>& seeds,
                                        ParallelExecutor& executor,
                                        const EpisodeOptions& options = {},
                                        const SuccessSensorFactory* sensors = nullptr);

/// The first `count` successful episodes of `controller` (a demonstrator)
/// on seeds DeriveSeed(seed, attempt), attempt = 0, 1, …, with trajectories
/// recorded; at most 3·count attempts, so a rare failed demonstration does not
/// end the recording. *attempts (if not null) receives the attempts made.
/// @throws InvalidArgument when count < 1.
/// @throws ExternalError when fewer than `count` attempts succeed, or from
///         Environment::Reset.
std::vector<EpisodeOutcome> RecordSuccessfulEpisodes(Environment& environment,
                                                     EpisodeController& controller, int count,
                                                     std::uint64_t seed, int* attempts = nullptr);

/// Seeds for `count` episodes of a run: DeriveSeed(run_seed, i).
std::vector<std::uint64_t> EpisodeSeeds(std::uint64_t run_seed, int count);

/// A binomial proportion's Wilson score interval.
struct ProportionInterval {
  double low = 0.0;
  double high = 1.0;
};

/// Wilson score interval for `successes` out of `trials` at the normal
/// quantile z (1.959964 for 95 %). trials = 0 gives [0, 1].
/// @throws InvalidArgument when successes > trials, either is negative or z <= 0.
ProportionInterval WilsonInterval(int successes, int trials, double z = 1.959963984540054);

/// Aggregate of a set of episodes.
struct EvaluationSummary {
  int episodes = 0;
  int successes = 0;
  /// successes / episodes (0 when there are none).
  double success_rate = 0.0;
  /// Wilson 95 % interval of the success rate.
  ProportionInterval interval;
  /// Mean control steps per episode.
  double mean_steps = 0.0;
  /// Episodes per end reason, by ToString(reason); reasons that never
  /// occurred are absent.
  std::map<std::string, int> reasons;
  /// Episodes that ended with kSimulationError: not the policy's failures.
  int simulation_errors = 0;
  /// Episodes that ended with kAborted (the robot was lost or halted, or the
  /// success sensor could not see): not counted at all. `episodes`,
  /// `successes` and the rates cover the others.
  int aborted = 0;
  /// Counted episodes whose progress a success sensor measured (a finite
  /// measured_progress); 0 without a sensor.
  int sensed = 0;
  /// Per-episode outcomes, in seed order.
  std::vector<EpisodeOutcome> outcomes;
  /// A one-line human-readable report.
  std::string Report() const;
};

/// Summarises outcomes (kept in the summary, in the given order).
EvaluationSummary Summarise(std::vector<EpisodeOutcome> outcomes);

/// Runs `policy` once per seed (RunEpisodes with one GmrController per
/// worker and, when `sensors` is given, one success sensor per worker) and
/// summarises.
/// @throws InvalidArgument when the policy's state dimension is not 3, or as
///         RunEpisodes.
/// @throws ExternalError when an environment cannot be made or reset, or a
///         sensor fails (SensorUnavailable).
EvaluationSummary EvaluatePolicy(const GmrPolicy& policy, const EnvironmentFactory& environments,
                                 const std::vector<std::uint64_t>& seeds,
                                 ParallelExecutor& executor, const EpisodeOptions& options = {},
                                 const SuccessSensorFactory* sensors = nullptr);

}  // namespace boptgmm
