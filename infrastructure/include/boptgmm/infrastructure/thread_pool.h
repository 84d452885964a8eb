#pragma once
/// @file
/// A fixed-size pool of worker threads for parallel-for loops.

#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace boptgmm {

/// N persistent threads that run one parallel loop at a time. The calling
/// thread takes part as worker 0, so a pool of size 1 starts no thread and
/// runs everything inline. Not copyable or movable; destroying the pool joins
/// its threads. ForEach may be called from one thread at a time.
class ThreadPool {
 public:
  /// @param num_workers total workers including the caller, >= 1; 0 means
  ///        std::thread::hardware_concurrency() (at least 1).
  explicit ThreadPool(int num_workers);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;
  ThreadPool(ThreadPool&&) = delete;
  ThreadPool& operator=(ThreadPool&&) = delete;

  int num_workers() const { return static_cast<int>(threads_.size()) + 1; }

  /// Calls task(i, worker) for every i in [0, count), indices handed out in
  /// increasing order to whichever worker is free, and returns when all calls
  /// have returned. `worker` is in [0, num_workers()) and unique among
  /// concurrent calls. If a call throws, indices not yet handed out are
  /// skipped and the first exception is rethrown here.
  void ForEach(int count, const std::function<void(int index, int worker)>& task);

 private:
  void WorkerLoop(int worker);
  void RunTasks(int worker);

  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable work_ready_;
  std::condition_variable work_done_;
  // The current loop, guarded by mutex_ (next_index_ too: tasks are coarse,
  // an episode each, so one lock per index costs nothing measurable).
  const std::function<void(int, int)>* task_ = nullptr;
  int count_ = 0;
  int next_index_ = 0;
  int busy_workers_ = 0;
  std::size_t generation_ = 0;
  bool stopping_ = false;
  std::exception_ptr first_error_;
};

}  // namespace boptgmm
