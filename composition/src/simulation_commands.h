#pragma once
// The simulation sub-commands of bopt-gmm (MuJoCo tasks). Same contract as
// commands.h: argv[0] is the command name, the result is the exit code.

#include <memory>

#include "boptgmm/application/ports/parallel_executor.h"
#include "boptgmm/infrastructure/thread_pool.h"

namespace boptgmm::cli {

/// `demos --task T --count N --seed S --out FILE`: scripted demonstrations.
int RunDemos(int argc, char** argv);
/// `evaluate --task T --policy FILE --episodes N --seed S [--threads M]`.
int RunEvaluate(int argc, char** argv);

/// The infrastructure thread pool behind the application's ParallelExecutor port.
class ThreadPoolExecutor final : public ParallelExecutor {
 public:
  /// @param workers total workers including the caller (0: one per core).
  explicit ThreadPoolExecutor(int workers) : pool_(workers) {}

 private:
  int DoNumWorkers() const override { return pool_.num_workers(); }
  void DoForEach(int count, const std::function<void(int, int)>& task) override {
    pool_.ForEach(count, task);
  }
  ThreadPool pool_;
};

}  // namespace boptgmm::cli
