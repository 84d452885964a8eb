#pragma once
// The episode-batch runner: runs a batch's missing episodes in parallel,
// one environment per worker (cell) kept across batches and one controller
// per worker and batch, and hands each finished episode, as a stored
// record, to the caller on one thread at a time.
//
// An aborted episode (the robot was lost, halted or faulted) is handed over
// as well (reason kAborted); the worker then drops its environment, asks the
// operator, and runs the episode again with the same seed on a fresh
// environment (Create reconnects and checks the robot) unless a stop was
// requested or the operator stopped the run. A cell that answered once and
// is unavailable now (EnvironmentUnavailable from Create or Reset) counts
// as one more aborted attempt, with nothing stored.
//
// With a success sensor factory, each worker also has its own sensor, made
// lazily with its environment (Create(worker)), kept across batches and
// dropped with the environment after an aborted attempt; a sensor that is
// unavailable (SensorUnavailable from Create, Start or Finish) is handled
// as an unavailable environment: a setup error until the cell's
// environment and sensor were both made once, then an aborted attempt for
// the operator.

#include <atomic>
#include <cstdint>
#include <functional>
#include <mutex>
#include <memory>
#include <string>
#include <vector>

#include "boptgmm/application/episodes.h"
#include "boptgmm/application/ports/cell_operator.h"
#include "boptgmm/application/ports/environment.h"
#include "boptgmm/application/ports/parallel_executor.h"
#include "boptgmm/application/ports/run_events.h"
#include "boptgmm/application/ports/success_sensor.h"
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
  // All arguments must outlive the runner. `cell_operator` may be null: then
  // an aborted episode, or a task whose scene a person resets, stops the run.
  // `sensors` may be null: then the environments judge their episodes.
  EpisodeBatchRunner(const EnvironmentFactory& environments, ParallelExecutor& executor,
                     const Clock& clock, const StopRequest& stop, CellOperator* cell_operator,
                     const SuccessSensorFactory* sensors = nullptr);
  EpisodeBatchRunner(const EpisodeBatchRunner&) = delete;
  EpisodeBatchRunner& operator=(const EpisodeBatchRunner&) = delete;
  ~EpisodeBatchRunner();

  // Runs the episodes of `batch` whose indices are `missing` (no episode
  // starts once a stop is requested or the operator stopped the run) and
  // calls `finished` with each record as it ends, aborted attempts
  // included, never concurrently. @throws what an environment, a controller
  // factory, the operator or `finished` throws, after the running episodes
  // end.
  void Run(const EpisodeBatch& batch, const std::vector<int>& missing,
           const ControllerFactory& controllers,
           const std::function<void(EpisodeRecord)>& finished);

  // Why the operator stopped the run, once they did (empty before).
  const std::string& operator_stop() const { return operator_stop_; }

 private:
  class StopWatch;

  // Deactivates and destroys a worker's environment (under slots_mutex_),
  // and destroys its sensor.
  void Drop(int worker);
  // Asks the operator (one call at a time); false when they stop the run.
  bool Ask(OperatorDecision (CellOperator::*question)(const OperatorPrompt&),
           const OperatorPrompt& prompt, const std::string& without_operator);

  const EnvironmentFactory& environments_;
  ParallelExecutor& executor_;
  const Clock& clock_;
  const StopRequest& stop_;
  CellOperator* cell_operator_;
  const SuccessSensorFactory* sensors_;
  std::vector<std::unique_ptr<Environment>> workers_;
  // Per worker, when there is a sensor factory; only its worker touches it.
  std::vector<std::unique_ptr<SuccessSensor>> worker_sensors_;
  // Guards the slots of workers_ against the stop watch, which halts them.
  std::mutex slots_mutex_;
  // Per worker: whether its cell answered once in this run, its environment
  // and sensor both made (then an EnvironmentUnavailable or
  // SensorUnavailable is a device to fix, not a setup error).
  std::vector<char> connected_;  // not vector<bool>: workers write their own entries concurrently
  std::mutex operator_mutex_;
  std::atomic<bool> operator_stopped_{false};
  std::string operator_stop_;  // written under operator_mutex_
};

}  // namespace boptgmm
