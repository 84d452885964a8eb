#include "boptgmm/infrastructure/thread_pool.h"

#include <stdexcept>
#include <string>

namespace boptgmm {

ThreadPool::ThreadPool(int num_workers) {
  if (num_workers < 0) {
    throw std::invalid_argument("ThreadPool: num_workers = " + std::to_string(num_workers) +
                                " < 0");
  }
  if (num_workers == 0) {
    num_workers = static_cast<int>(std::thread::hardware_concurrency());
    if (num_workers < 1) num_workers = 1;
  }
  threads_.reserve(static_cast<std::size_t>(num_workers - 1));
  for (int worker = 1; worker < num_workers; ++worker) {
    threads_.emplace_back([this, worker] { WorkerLoop(worker); });
  }
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  work_ready_.notify_all();
  for (std::thread& thread : threads_) thread.join();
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
