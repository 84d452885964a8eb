#pragma once
// The episode-batch runner: runs a batch's missing episodes in parallel,
// one environment per worker (kept across batches) and one controller per
// worker and batch, and hands each finished episode, as a stored record, to
// the caller on one thread at a time.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "boptgmm/application/episodes.h"
#include "boptgmm/application/ports/environment.h"
#include "boptgmm/application/ports/parallel_executor.h"
#include "boptgmm/application/ports/run_events.h"
#include "boptgmm/application/ports/trial_store.h"
#include "boptgmm/application/run_method.h"

namespace boptgmm {

// One batch: the episodes of one trial or one deep evaluation.
struct EpisodeBatch {
  EpisodeSet set = EpisodeSet::kTraining;
  int owner = 0;
  // Every episode's seed, by index.
  std::vector<std::uint64_t> seeds;
  EpisodeRecording recording = EpisodeRecording::kOutcomeOnly;
};

class EpisodeBatchRunner {
 public:
  // All arguments must outlive the runner.
  EpisodeBatchRunner(const EnvironmentFactory& environments, ParallelExecutor& executor,
                     const Clock& clock, const StopRequest& stop);
  EpisodeBatchRunner(const EpisodeBatchRunner&) = delete;
  EpisodeBatchRunner& operator=(const EpisodeBatchRunner&) = delete;

  // Runs the episodes of `batch` whose indices are `missing` (no episode
  // starts once a stop is requested) and calls `finished` with each record
  // as it ends, never concurrently. @throws what an environment, a
  // controller factory or `finished` throws, after the running episodes end.
  void Run(const EpisodeBatch& batch, const std::vector<int>& missing,
           const ControllerFactory& controllers,
           const std::function<void(EpisodeRecord)>& finished);

 private:
  const EnvironmentFactory& environments_;
  ParallelExecutor& executor_;
  const Clock& clock_;
  const StopRequest& stop_;
  std::vector<std::unique_ptr<Environment>> workers_;
};

}  // namespace boptgmm
