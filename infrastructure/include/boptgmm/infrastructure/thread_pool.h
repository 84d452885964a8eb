#pragma once
/// @file
/// A fixed-size pool of worker threads for parallel-for loops.

#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace boptgmm {

/// The largest worker count a ThreadPool accepts: 4 per hardware thread
/// (std::thread::hardware_concurrency()), and never less than 256. Episodes
/// are CPU-bound, so more workers than hardware threads only add switching;
/// the cap turns a typo such as 100000 into an error instead of tens of
/// thousands of threads.
int MaxThreadPoolWorkers() noexcept;

/// Empty if ThreadPool accepts `num_workers` (0 <= num_workers <=
/// MaxThreadPoolWorkers()); otherwise why not, worded to follow the name of
/// the setting, e.g. "must be in [0, 256] (...), got 100000". Lets a command
/// line name its own flag in the error.
std::string ThreadPoolWorkersError(int num_workers);

/// Starts one thread running `body` and returns it, as std::thread's
/// constructor does; throws std::system_error when the system refuses.
using ThreadStarter = std::function<std::thread(std::function<void()> body)>;

/// N persistent threads that run one parallel loop at a time. The calling
/// thread takes part as worker 0, so a pool of size 1 starts no thread and
/// runs everything inline. Not copyable or movable; destroying the pool joins
/// its threads. ForEach may be called from one thread at a time.
class ThreadPool {
 public:
  /// @param num_workers total workers including the caller, in
  ///        [0, MaxThreadPoolWorkers()]; 0 means
  ///        std::thread::hardware_concurrency() (at least 1).
  /// @param start_thread how each of the num_workers - 1 threads is started;
  ///        tests inject failures here.
  /// @throws InvalidArgument if num_workers is out of range.
  /// @throws ExternalError if the system refuses a thread (a process or
  ///         memory limit: `ulimit -u`, a container's pids limit). The
  ///         threads started before are stopped and joined first; the message
  ///         gives the system's reason and how many were asked for and started.
  explicit ThreadPool(int num_workers, const ThreadStarter& start_thread = StartStdThread);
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

  /// The default ThreadStarter: std::thread(std::move(body)).
  static std::thread StartStdThread(std::function<void()> body);

 private:
  void WorkerLoop(int worker);
  void RunTasks(int worker);
  void StopAndJoin() noexcept;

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
