#include "imfphd/core/thread_pool.hpp"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <fstream>
#include <iterator>
#include <string>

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

std::string_view trimmed(std::string_view s) {
  const auto space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
  while (!s.empty() && space(s.front())) s.remove_prefix(1);
  while (!s.empty() && space(s.back())) s.remove_suffix(1);
  return s;
}

std::optional<std::int64_t> whole_number(std::string_view s) {
  s = trimmed(s);
  std::int64_t value = 0;
  const auto [end, error] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (s.empty() || error != std::errc() || end != s.data() + s.size()) return std::nullopt;
  return value;
}

#if defined(__linux__)
std::optional<std::string> file_text(const std::string& path) {
  std::ifstream in(path);
  if (!in) return std::nullopt;
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Whether the comma-separated list holds `item` ("cpu,cpuacct" holds "cpu", "cpuset" does not).
bool lists(std::string_view list, std::string_view item) {
  while (!list.empty()) {
    const auto comma = list.find(',');
    if (list.substr(0, comma) == item) return true;
    if (comma == std::string_view::npos) break;
    list.remove_prefix(comma + 1);
  }
  return false;
}

// Calls f(line) for every line of text.
template <class F>
void for_each_line(std::string_view text, F&& f) {
  while (!text.empty()) {
    const auto end = text.find('\n');
    f(text.substr(0, end));
    if (end == std::string_view::npos) break;
    text.remove_prefix(end + 1);
  }
}

// The tightest limit limit_at(dir) gives for the group at mount + relative and each of its
// ancestors up to the mount: a parent's limit binds its children too.
template <class LimitAt>
std::optional<std::size_t> tightest_limit(const std::string& mount, std::string relative,
                                          LimitAt&& limit_at) {
  std::optional<std::size_t> best;
  for (;;) {
    if (const auto n = limit_at(mount + relative)) best = best ? std::min(*best, *n) : *n;
    if (relative.empty() || relative == "/") return best;
    const auto slash = relative.rfind('/');  // "/a/b" -> "/a" -> "" (the mount itself)
    relative.resize(slash == std::string::npos ? 0 : slash);
  }
}

// The CPU-time limit of this process's control group, from /proc/self/cgroup and the cgroup
// mounts in /proc/self/mountinfo; nullopt when there is none or it cannot be read.
std::optional<std::size_t> cgroup_cpu_limit() {
  const auto groups = file_text("/proc/self/cgroup");
  const auto mounts = file_text("/proc/self/mountinfo");
  if (!groups || !mounts) return std::nullopt;
  std::optional<std::string> v2_group, v1_group;  // the group's path in each hierarchy
  for_each_line(*groups, [&](std::string_view line) {
    const auto first = line.find(':');
    const auto second = first == std::string_view::npos ? first : line.find(':', first + 1);
    if (second == std::string_view::npos) return;
    const auto id = line.substr(0, first), controllers = line.substr(first + 1, second - first - 1);
    const std::string path(line.substr(second + 1));
    if (id == "0" && controllers.empty()) v2_group = path;
    if (lists(controllers, "cpu")) v1_group = path;
  });
  std::optional<std::size_t> best;
  const auto tighten = [&](std::optional<std::size_t> n) {
    if (n) best = best ? std::min(*best, *n) : *n;
  };
  // A mountinfo line: "id parent major:minor root mount-point options ... - type source super-options".
  for_each_line(*mounts, [&](std::string_view line) {
    const auto dash = line.find(" - ");
    if (dash == std::string_view::npos) return;
    std::string_view fields[5];
    std::string_view left = line.substr(0, dash);
    for (auto& field : fields) {
      const auto space = left.find(' ');
      field = left.substr(0, space);
      left.remove_prefix(space == std::string_view::npos ? left.size() : space + 1);
    }
    std::string_view right = line.substr(dash + 3);
    const auto type = right.substr(0, right.find(' '));
    const auto super_options = right.substr(right.rfind(' ') + 1);
    const std::string root(fields[3]), mount(fields[4]);
    // The group's path below the mount: a mount of a sub-tree (a container's) has that tree as root.
    const auto below_mount = [&](const std::string& group) {
      const bool inside =
          group.starts_with(root) && (group.size() == root.size() || group[root.size()] == '/');
      return root == "/" || !inside ? group : group.substr(root.size());
    };
    if (type == "cgroup2" && v2_group)
      tighten(tightest_limit(mount, below_mount(*v2_group), [](const std::string& dir) {
        const auto text = file_text(dir + "/cpu.max");
        return text ? cpu_limit_from_cpu_max(*text) : std::nullopt;
      }));
    if (type == "cgroup" && v1_group && lists(super_options, "cpu"))
      tighten(tightest_limit(mount, below_mount(*v1_group), [](const std::string& dir) {
        const auto quota = file_text(dir + "/cpu.cfs_quota_us");
        const auto period = file_text(dir + "/cpu.cfs_period_us");
        return quota && period ? cpu_limit_from_quota(*quota, *period) : std::nullopt;
      }));
  });
  return best;
}
#endif

}  // namespace

std::optional<std::size_t> cpu_limit_from_quota(std::string_view quota, std::string_view period) {
  const auto q = whole_number(quota), p = whole_number(period);
  if (!q || !p || *q <= 0 || *p <= 0) return std::nullopt;
  return static_cast<std::size_t>(*q / *p + (*q % *p != 0 ? 1 : 0));
}

std::optional<std::size_t> cpu_limit_from_cpu_max(std::string_view line) {
  line = trimmed(line);
  const auto space = line.find(' ');
  if (space == std::string_view::npos) return std::nullopt;
  return cpu_limit_from_quota(line.substr(0, space), line.substr(space + 1));
}

std::size_t hardware_threads() {
  static const std::size_t count = [] {
    auto n = static_cast<std::size_t>(std::thread::hardware_concurrency());
#if defined(__linux__)
    cpu_set_t allowed;
    CPU_ZERO(&allowed);
    if (sched_getaffinity(0, sizeof(allowed), &allowed) == 0 && CPU_COUNT(&allowed) > 0)
      n = static_cast<std::size_t>(CPU_COUNT(&allowed));
    // A limit of CPU time lets the threads run side by side only until the period's quota is
    // spent; past the limit's CPUs, threads add waiting, not work.
    try {
      if (const auto limit = cgroup_cpu_limit(); limit && (n == 0 || *limit < n)) n = *limit;
    } catch (...) {  // a limit that cannot be read is no limit
    }
#endif
    return n;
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
