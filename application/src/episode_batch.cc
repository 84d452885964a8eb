#include "episode_batch.h"

#include <chrono>
#include <thread>
#include <utility>

#include "boptgmm/domain/errors.h"

namespace boptgmm {
namespace {

std::string EpisodeName(const EpisodeBatch& batch, int index) {
  return std::string(batch.set == EpisodeSet::kTraining ? "training trial " : "evaluation ") +
         std::to_string(batch.owner) + ", episode " + std::to_string(index);
}

}  // namespace

EpisodeBatchRunner::EpisodeBatchRunner(const EnvironmentFactory& environments,
                                       ParallelExecutor& executor, const Clock& clock,
                                       const StopRequest& stop, CellOperator* cell_operator,
                                       const SuccessSensorFactory* sensors)
    : environments_(environments),
      executor_(executor),
      clock_(clock),
      stop_(stop),
      cell_operator_(cell_operator),
      sensors_(sensors),
      workers_(static_cast<std::size_t>(executor.num_workers())),
      worker_sensors_(workers_.size()),
      connected_(workers_.size(), 0) {}

EpisodeBatchRunner::~EpisodeBatchRunner() {
  for (auto& environment : workers_) {
    if (environment) environment->Deactivate();
  }
}

// Halts every worker's environment while a stop is requested, for as long
// as it lives (one batch), polling every 20 ms.
class EpisodeBatchRunner::StopWatch {
 public:
  StopWatch(EpisodeBatchRunner& runner, bool enabled) : runner_(runner) {
    if (enabled) thread_ = std::thread([this] { Watch(); });
  }
  ~StopWatch() {
    done_.store(true);
    if (thread_.joinable()) thread_.join();
  }
  StopWatch(const StopWatch&) = delete;
  StopWatch& operator=(const StopWatch&) = delete;

 private:
  void Watch() {
    while (!done_.load()) {
      // Again every period while the stop stands: a Reset that began just
      // after one Halt clears it.
      if (runner_.stop_.requested()) {
        const std::lock_guard<std::mutex> lock(runner_.slots_mutex_);
        for (auto& environment : runner_.workers_) {
          if (environment) environment->Halt();
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }

  EpisodeBatchRunner& runner_;
  std::atomic<bool> done_{false};
  std::thread thread_;
};

void EpisodeBatchRunner::Drop(int worker) {
  worker_sensors_[static_cast<std::size_t>(worker)].reset();
  const std::lock_guard<std::mutex> lock(slots_mutex_);
  std::unique_ptr<Environment>& environment = workers_[static_cast<std::size_t>(worker)];
  if (environment) environment->Deactivate();
  environment.reset();
}

bool EpisodeBatchRunner::Ask(OperatorDecision (CellOperator::*question)(const OperatorPrompt&),
                             const OperatorPrompt& prompt, const std::string& without_operator) {
  const std::lock_guard<std::mutex> lock(operator_mutex_);
  if (operator_stopped_.load()) return false;
  OperatorDecision decision = OperatorDecision::kStopRun;
  std::string why = without_operator;
  if (cell_operator_ != nullptr) {
    decision = (cell_operator_->*question)(prompt);
    why = "stopped by the operator after " + prompt.episode +
          (prompt.message.empty() ? "" : " (" + prompt.message + ")");
  }
  if (decision == OperatorDecision::kContinue) return true;
  operator_stop_ = why;
  operator_stopped_.store(true);
  return false;
}

void EpisodeBatchRunner::Run(const EpisodeBatch& batch, const std::vector<int>& missing,
                             const ControllerFactory& controllers,
                             const std::function<void(EpisodeRecord)>& finished) {
  if (missing.empty()) return;
  const bool keep_positions = batch.recording == EpisodeRecording::kSuccessfulPositions;
  const EnvironmentInfo& info = environments_.info();
  const EpisodeOptions options{.record_trajectory = keep_positions,
                               .halt_on = info.halt_on_stop ? &stop_ : nullptr};
  std::vector<std::unique_ptr<EpisodeController>> controller_of(workers_.size());
  std::mutex mutex;
  // On a cell that halts on stop, a stop request also cuts short a wait
  // inside Reset (a reset reply, a robot coming back), not only a step.
  StopWatch watch(*this, info.halt_on_stop);
  executor_.ForEach(static_cast<int>(missing.size()), [&](int task, int worker) {
    auto& environment = workers_[static_cast<std::size_t>(worker)];
    auto& sensor = worker_sensors_[static_cast<std::size_t>(worker)];
    auto& controller = controller_of[static_cast<std::size_t>(worker)];
    const int index = missing[static_cast<std::size_t>(task)];
    const std::uint64_t seed = batch.seeds[static_cast<std::size_t>(index)];
    OperatorPrompt prompt{.cell = environments_.CellName(worker),
                          .task = info.name,
                          .episode = EpisodeName(batch, index),
                          .message = ""};
    // Until the episode counts (or the run stops): an aborted attempt is
    // stored apart and run again with the same seed.
    while (!stop_.requested() && !operator_stopped_.load()) {
      if (info.scene_reset_by_operator &&
          !Ask(&CellOperator::ResetScene, prompt,
               "the task needs a person to reset the scene, and no operator was given")) {
        return;
      }
      if (!controller) {
        controller = controllers();
        if (!controller) throw InvalidArgument("the run's controller factory made no controller");
      }
      const auto begin = clock_.Monotonic();
      EpisodeOutcome episode;
      // A cell that never answered in this run is a setup error (rethrown);
      // one that answered before is a device to fix: one more aborted
      // attempt (nothing is stored), and the operator decides. False when
      // the run stops.
      const auto unavailable = [&](const std::string& device, const char* what) {
        Drop(worker);
        // Halted in a wait by a stop request: the run stops, nothing lost.
        if (stop_.requested()) return false;
        if (connected_[static_cast<std::size_t>(worker)] == 0) throw;
        prompt.message = what;
        return Ask(&CellOperator::EpisodeAborted, prompt,
                   device + " is not available (" + prompt.message + ") and no operator was given");
      };
      try {
        if (!environment) {
          std::unique_ptr<Environment> fresh = environments_.Create(worker);
          const std::lock_guard<std::mutex> lock(slots_mutex_);
          environment = std::move(fresh);
        }
        if (sensors_ != nullptr && !sensor) sensor = sensors_->Create(worker);
        connected_[static_cast<std::size_t>(worker)] = 1;
        EpisodeOptions episode_options = options;
        episode_options.sensor = sensor.get();
        episode = RunEpisode(*environment, *controller, seed, episode_options);
      } catch (const EnvironmentUnavailable& error) {
        if (!unavailable("the robot", error.what())) return;
        continue;
      } catch (const SensorUnavailable& error) {
        if (!unavailable("the success sensor", error.what())) return;
        continue;
      }
      EpisodeRecord record;
      record.set = batch.set;
      record.owner = batch.owner;
      record.index = index;
      record.seed = seed;
      record.reason = episode.reason;
      record.steps = episode.steps;
      record.final_progress = episode.final_progress;
      record.measured_progress = episode.measured_progress;
      record.duration_seconds = (clock_.Monotonic() - begin).count();
      record.message = episode.message;
      if (keep_positions && episode.success()) {
        record.positions.resize(static_cast<Eigen::Index>(episode.trajectory.size()), 3);
        for (std::size_t row = 0; row < episode.trajectory.size(); ++row) {
          record.positions.row(static_cast<Eigen::Index>(row)) =
              episode.trajectory[row].observation.p_object_ee.transpose();
        }
      }
      const bool aborted = record.reason == EpisodeStatus::kAborted;
      {
        const std::lock_guard<std::mutex> lock(mutex);
        finished(std::move(record));
      }
      if (!aborted) return;
      // The robot may be gone or faulted, the camera blocked: reconnect
      // (and re-check) both before the next attempt.
      Drop(worker);
      if (stop_.requested()) return;
      prompt.message = episode.message;
      if (!Ask(&CellOperator::EpisodeAborted, prompt,
               "an episode was aborted (" + episode.message + ") and no operator was given")) {
        return;
      }
    }
  });
}

}  // namespace boptgmm
