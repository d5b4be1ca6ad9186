#pragma once
// Ctrl-C (SIGINT) and SIGTERM as a request to stop: while an InterruptGuard lives, the signals
// only set a flag that long jobs poll between units of work, so they can stop cleanly.
#include <atomic>

namespace imfphd::cli {

class InterruptGuard {
 public:
  // Installs the handlers (and clears the flag); the previous handlers come back on destruction.
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;

  // The flag the handlers set.
  static const std::atomic<bool>& flag();
  static bool requested() { return flag().load(); }
  // The signal received (SIGINT or SIGTERM), 0 if none.
  static int signal_number();
};

}  // namespace imfphd::cli
