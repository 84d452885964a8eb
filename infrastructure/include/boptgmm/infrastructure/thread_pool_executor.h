#pragma once
/// @file
/// The thread pool behind the application's ParallelExecutor port.

#include <functional>

#include "boptgmm/application/ports/parallel_executor.h"
#include "boptgmm/infrastructure/thread_pool.h"

namespace boptgmm {

/// Runs a use-case's parallel work on a ThreadPool. Not copyable or movable.
class ThreadPoolExecutor final : public ParallelExecutor {
 public:
  /// @param workers total workers including the caller, >= 1; 0 means one
  ///        per core.
  explicit ThreadPoolExecutor(int workers) : pool_(workers) {}

 private:
  int DoNumWorkers() const override { return pool_.num_workers(); }
  void DoForEach(int count, const std::function<void(int, int)>& task) override {
    pool_.ForEach(count, task);
  }
  ThreadPool pool_;
};

}  // namespace boptgmm
