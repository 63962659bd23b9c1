// A small fixed thread pool for tile-parallel rendering. The calling thread
// takes part in the work. Work items are claimed through an atomic counter, so
// which thread does what varies, and nothing a task writes may depend on it.
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace procamsim {

class ThreadPool {
 public:
  // threads <= 0 means std::thread::hardware_concurrency().
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return int(workers_.size()) + 1; }

  // Calls fn(i) for every i in [0, n), in parallel; returns when all are done.
  // Floating point runs with flush-to-zero / denormals-are-zero on every thread.
  void ParallelFor(int n, const std::function<void(int)>& fn);

 private:
  void WorkerLoop();
  void RunItems();

  std::vector<std::thread> workers_;
  std::mutex mu_;
  std::condition_variable cv_work_, cv_done_;
  const std::function<void(int)>* fn_ = nullptr;
  int n_ = 0;
  std::atomic<int> next_{0};
  int active_ = 0;
  uint64_t generation_ = 0;
  bool stop_ = false;
};

// Sets FTZ/DAZ for the current thread; returns the previous MXCSR.
unsigned EnableFlushToZero();
void RestoreMxcsr(unsigned mxcsr);

}  // namespace procamsim
