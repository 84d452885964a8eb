#pragma once
/// @file
/// The port through which use-cases run independent tasks in parallel (a
/// thread pool in infrastructure, or a serial loop in tests).

#include <functional>

namespace boptgmm {

/// Runs `count` independent tasks on a fixed set of workers. Not copyable or
/// movable.
class ParallelExecutor {
 public:
  virtual ~ParallelExecutor() = default;
  ParallelExecutor(const ParallelExecutor&) = delete;
  ParallelExecutor& operator=(const ParallelExecutor&) = delete;
  ParallelExecutor(ParallelExecutor&&) = delete;
  ParallelExecutor& operator=(ParallelExecutor&&) = delete;

  /// Number of workers (>= 1); worker indices passed to tasks are below it.
  int num_workers() const { return DoNumWorkers(); }

  /// Calls task(i, worker) once for every i in [0, count), in any order and
  /// concurrently, where `worker` identifies the calling worker (no two
  /// concurrent calls share one). Returns when every call has returned. If a
  /// call throws, tasks not yet started are skipped and the first exception
  /// is rethrown here once the running calls have returned.
  void ForEach(int count, const std::function<void(int index, int worker)>& task) {
    DoForEach(count, task);
  }

 protected:
  ParallelExecutor() = default;

 private:
  virtual int DoNumWorkers() const = 0;
  virtual void DoForEach(int count, const std::function<void(int, int)>& task) = 0;
};

/// Runs every task in order on the calling thread (worker 0).
class SerialExecutor final : public ParallelExecutor {
 public:
  SerialExecutor() = default;

 private:
  int DoNumWorkers() const override { return 1; }
  void DoForEach(int count, const std::function<void(int, int)>& task) override {
    for (int i = 0; i < count; ++i) task(i, 0);  // an exception skips the rest
  }
};

}  // namespace boptgmm
