#include "episode_batch.h"

#include <mutex>
#include <utility>

#include "boptgmm/domain/errors.h"

namespace boptgmm {

EpisodeBatchRunner::EpisodeBatchRunner(const EnvironmentFactory& environments,
                                       ParallelExecutor& executor, const Clock& clock,
                                       const StopRequest& stop)
    : environments_(environments),
      executor_(executor),
      clock_(clock),
      stop_(stop),
      workers_(static_cast<std::size_t>(executor.num_workers())) {}

void EpisodeBatchRunner::Run(const EpisodeBatch& batch, const std::vector<int>& missing,
                             const ControllerFactory& controllers,
                             const std::function<void(EpisodeRecord)>& finished) {
  if (missing.empty()) return;
  const bool keep_positions = batch.recording == EpisodeRecording::kSuccessfulPositions;
  const EpisodeOptions options{.record_trajectory = keep_positions};
  std::vector<std::unique_ptr<EpisodeController>> controller_of(workers_.size());
  std::mutex mutex;
  executor_.ForEach(static_cast<int>(missing.size()), [&](int task, int worker) {
    if (stop_.requested()) return;
    auto& environment = workers_[static_cast<std::size_t>(worker)];
    auto& controller = controller_of[static_cast<std::size_t>(worker)];
    if (!environment) environment = environments_.Create();
    if (!controller) {
      controller = controllers();
      if (!controller) throw InvalidArgument("the run's controller factory made no controller");
    }
    const int index = missing[static_cast<std::size_t>(task)];
    const std::uint64_t seed = batch.seeds[static_cast<std::size_t>(index)];
    const auto begin = clock_.Monotonic();
    EpisodeOutcome episode = RunEpisode(*environment, *controller, seed, options);
    EpisodeRecord record;
    record.set = batch.set;
    record.owner = batch.owner;
    record.index = index;
    record.seed = seed;
    record.reason = episode.reason;
    record.steps = episode.steps;
    record.final_progress = episode.final_progress;
    record.duration_seconds = (clock_.Monotonic() - begin).count();
    record.message = episode.message;
    if (keep_positions && episode.success()) {
      record.positions.resize(static_cast<Eigen::Index>(episode.trajectory.size()), 3);
      for (std::size_t row = 0; row < episode.trajectory.size(); ++row) {
        record.positions.row(static_cast<Eigen::Index>(row)) =
            episode.trajectory[row].observation.p_object_ee.transpose();
      }
    }
    const std::lock_guard<std::mutex> lock(mutex);
    finished(std::move(record));
  });
}

}  // namespace boptgmm
