#include "boptgmm/infrastructure/thread_pool.h"

#include <algorithm>
#include <system_error>
#include <utility>

#include "boptgmm/domain/errors.h"

namespace boptgmm {
namespace {

int HardwareThreads() noexcept {
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

}  // namespace

int MaxThreadPoolWorkers() noexcept { return std::max(256, 4 * HardwareThreads()); }

std::string ThreadPoolWorkersError(int num_workers) {
  const int limit = MaxThreadPoolWorkers();
  if (num_workers >= 0 && num_workers <= limit) return {};
  return "must be in [0, " + std::to_string(limit) +
         "] (0 means one per hardware thread; the maximum is 4 per hardware thread, of which "
         "this machine has " +
         std::to_string(HardwareThreads()) + ", and at least 256), got " +
         std::to_string(num_workers);
}

std::thread ThreadPool::StartStdThread(std::function<void()> body) {
  return std::thread(std::move(body));
}

ThreadPool::ThreadPool(int num_workers, const ThreadStarter& start_thread) {
  if (const std::string error = ThreadPoolWorkersError(num_workers); !error.empty()) {
    throw InvalidArgument("ThreadPool: num_workers " + error);
  }
  if (num_workers == 0) num_workers = HardwareThreads();
  const int wanted = num_workers - 1;
  // Reserved up front, so storing a started thread cannot throw and leave it
  // joinable and unowned.
  threads_.reserve(static_cast<std::size_t>(wanted));
  for (int worker = 1; worker < num_workers; ++worker) {
    try {
      threads_.push_back(start_thread([this, worker] { WorkerLoop(worker); }));
    } catch (const std::system_error& e) {
      // Without this the members' destructors would run under live workers
      // that wait on them, which hangs or terminates the process.
      const int started = static_cast<int>(threads_.size());
      StopAndJoin();
      throw ExternalError("the system refused to start worker thread " +
                          std::to_string(started + 1) + " of the " + std::to_string(wanted) +
                          " asked for (" + std::to_string(num_workers) +
                          " workers including the calling thread): " + e.what() + "; the " +
                          std::to_string(started) +
                          " started were stopped. Ask for fewer workers, or raise the limit on "
                          "processes and threads (ulimit -u, a container's pids limit)");
    } catch (...) {
      StopAndJoin();
      throw;
    }
  }
}

ThreadPool::~ThreadPool() { StopAndJoin(); }

void ThreadPool::StopAndJoin() noexcept {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  work_ready_.notify_all();
  for (std::thread& thread : threads_) {
    if (thread.joinable()) thread.join();
  }
}

void ThreadPool::ForEach(int count, const std::function<void(int, int)>& task) {
  if (count <= 0) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    task_ = &task;
    count_ = count;
    next_index_ = 0;
    busy_workers_ = static_cast<int>(threads_.size());
    first_error_ = nullptr;
    ++generation_;
  }
  work_ready_.notify_all();
  RunTasks(0);
  std::exception_ptr error;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    work_done_.wait(lock, [this] { return busy_workers_ == 0; });
    task_ = nullptr;
    error = first_error_;
    first_error_ = nullptr;
  }
  if (error) std::rethrow_exception(error);
}

void ThreadPool::WorkerLoop(int worker) {
  std::size_t seen_generation = 0;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      work_ready_.wait(lock, [&] { return stopping_ || generation_ != seen_generation; });
      if (stopping_) return;
      seen_generation = generation_;
    }
    RunTasks(worker);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      --busy_workers_;
    }
    work_done_.notify_one();
  }
}

void ThreadPool::RunTasks(int worker) {
  for (;;) {
    int index = 0;
    const std::function<void(int, int)>* task = nullptr;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (next_index_ >= count_) return;
      index = next_index_++;
      task = task_;
    }
    try {
      (*task)(index, worker);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!first_error_) first_error_ = std::current_exception();
      next_index_ = count_;  // skip what has not started
    }
  }
}

}  // namespace boptgmm
