#include "imfphd/filters/thread_pool.hpp"

#include <chrono>

#if defined(__linux__)
#include <sched.h>
#endif

namespace imfphd {
namespace {

// How long a thread polls for what it waits on before it sleeps. The steps of a scan follow one
// another within microseconds, and waking a sleeping thread took longer than most steps last on
// the virtual machines this was measured on; past this the thread sleeps, so an idle pool costs
// nothing.
constexpr auto kPollFor = std::chrono::microseconds(100);

void pause() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#else
  std::this_thread::yield();
#endif
}

// Polls done() for up to kPollFor; true if it came true.
template <class Done>
bool poll(Done&& done) {
  const auto until = std::chrono::steady_clock::now() + kPollFor;
  for (;;) {
    for (int i = 0; i < 64; ++i) {
      if (done()) return true;
      pause();
    }
    if (std::chrono::steady_clock::now() >= until) return false;
  }
}

}  // namespace

std::size_t hardware_threads() {
  static const std::size_t count = [] {
#if defined(__linux__)
    cpu_set_t allowed;
    CPU_ZERO(&allowed);
    if (sched_getaffinity(0, sizeof(allowed), &allowed) == 0) {
      const int n = CPU_COUNT(&allowed);
      if (n > 0) return static_cast<std::size_t>(n);
    }
#endif
    return static_cast<std::size_t>(std::thread::hardware_concurrency());
  }();
  return count;
}

ThreadPool& ThreadPool::shared() {
  static ThreadPool pool;
  return pool;
}

ThreadPool::~ThreadPool() {
  {
    const std::lock_guard lock(mutex_);
    stop_ = true;
    generation_.fetch_add(1, std::memory_order_release);
  }
  wake_.notify_all();
  for (auto& t : threads_) t.join();
}

bool ThreadPool::try_run_erased(std::size_t workers, const void* work, Trampoline call) {
  bool expected = false;
  if (!busy_.compare_exchange_strong(expected, true, std::memory_order_acquire)) return false;
  {
    const std::lock_guard lock(mutex_);
    try {
      while (threads_.size() + 1 < workers)
        threads_.emplace_back(&ThreadPool::worker_loop, this, threads_.size() + 1);
    } catch (...) {  // no more threads to be had: the caller does without the pool
      busy_.store(false, std::memory_order_release);
      return false;
    }
    work_ = work;
    call_ = call;
    job_workers_ = workers;
    running_.store(workers > 0 ? workers - 1 : 0, std::memory_order_relaxed);
    generation_.fetch_add(1, std::memory_order_release);  // publishes the job to polling workers
  }
  wake_.notify_all();
  if (workers > 0) call(work, 0);
  const auto finished = [this] { return running_.load(std::memory_order_acquire) == 0; };
  if (!poll(finished)) {
    std::unique_lock lock(mutex_);
    done_.wait(lock, finished);
  }
  busy_.store(false, std::memory_order_release);
  return true;
}

void ThreadPool::worker_loop(std::size_t id) {
  // Started while the caller holds the mutex, for the job it is setting up: take part in it.
  std::uint64_t seen = generation_.load(std::memory_order_acquire);
  {
    const std::lock_guard lock(mutex_);
    seen = generation_.load(std::memory_order_acquire) - 1;
  }
  for (;;) {
    const auto published = [&] { return generation_.load(std::memory_order_acquire) != seen; };
    if (!poll(published)) {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, published);
    }
    const void* work = nullptr;
    Trampoline call = nullptr;
    std::size_t workers = 0;
    {
      const std::lock_guard lock(mutex_);
      if (stop_) return;
      seen = generation_.load(std::memory_order_acquire);
      work = work_;
      call = call_;
      workers = job_workers_;
    }
    if (id >= workers) continue;
    call(work, id);
    if (running_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
      const std::lock_guard lock(mutex_);  // so the caller cannot miss the notification
      done_.notify_one();
    }
  }
}

}  // namespace imfphd
