#pragma once
// Worker threads kept for the life of the process, so that a parallel step of a scan costs a
// wake-up rather than the start and join of a thread. A scan has about ten parallel steps; on
// the 25-tile world (3 ms per scan) starting threads for each made two threads slower than one.
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string_view>
#include <thread>
#include <vector>

namespace imfphd {

// The CPUs this process may run on: its affinity mask where the system has one (taskset, cpusets
// and containers narrow it, and std::thread::hardware_concurrency() counts the whole machine
// regardless), else hardware_concurrency(); 0 when neither says. A CPU-time limit of the process's
// control group (cgroup v2 cpu.max, v1 cpu.cfs_quota_us, as `docker --cpus` and Kubernetes CPU
// limits set) lowers it to the limit rounded up, counting the group's ancestors too. Read once.
std::size_t hardware_threads();

// The CPUs a CFS bandwidth limit of `quota` microseconds per `period` allows, rounded up; nullopt
// for no limit ("max" or -1) or text that is not a limit. Both as the cgroup files hold them.
std::optional<std::size_t> cpu_limit_from_quota(std::string_view quota, std::string_view period);
// The same from a cgroup v2 cpu.max line, "quota period" ("max 100000" is no limit).
std::optional<std::size_t> cpu_limit_from_cpu_max(std::string_view line);

class ThreadPool {
 public:
  // The pool every parallel_chunks call shares. It starts threads as callers first ask for them.
  static ThreadPool& shared();

  ThreadPool() = default;
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;
  ~ThreadPool();

  // Calls work(worker) once for every worker in 0..workers-1, worker 0 on the calling thread,
  // and returns when all have returned. work must not throw. The pool runs one job at a time:
  // while another caller's job runs (or from inside a job) it runs nothing and returns false,
  // and the caller does the work some other way.
  template <class Work>
  bool try_run(std::size_t workers, const Work& work) {
    return try_run_erased(workers, &work,
                          [](const void* w, std::size_t worker) { (*static_cast<const Work*>(w))(worker); });
  }

 private:
  using Trampoline = void (*)(const void*, std::size_t);
  bool try_run_erased(std::size_t workers, const void* work, Trampoline call);
  void worker_loop(std::size_t id);

  std::atomic<bool> busy_{false};
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::vector<std::thread> threads_;  // worker i + 1 is threads_[i]
  const void* work_ = nullptr;
  Trampoline call_ = nullptr;
  std::size_t job_workers_ = 0;
  std::atomic<std::size_t> running_{0};       // pool workers still in the current job
  std::atomic<std::uint64_t> generation_{0};  // one more for every job (and for stopping)
  bool stop_ = false;
};

}  // namespace imfphd
