#pragma once
// One updating progress line on stderr ("runs done, rate, time left"), shown only when stderr is a
// terminal so that logs and pipes stay clean.
#include <chrono>
#include <cstddef>
#include <mutex>
#include <ostream>

namespace imfphd::cli {

// True when standard error is a terminal.
bool stderr_is_terminal();

class ProgressLine {
 public:
  // `enabled` false makes every call a no-op.
  ProgressLine(std::size_t total, std::ostream& out, bool enabled);
  // Records `done` completed units; redraws at most a few times a second (and at the end).
  // Safe to call from several threads.
  void update(std::size_t done);
  // Clears the line (call before printing anything else).
  void finish();

 private:
  std::size_t total_;
  std::ostream& out_;
  bool enabled_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
  std::mutex mutex_;
};

}  // namespace imfphd::cli
