#include "progress.hpp"

#include <unistd.h>

#include <cstdio>
#include <iomanip>
#include <sstream>

namespace imfphd::cli {

bool stderr_is_terminal() {
  return ::isatty(STDERR_FILENO) == 1;
}

ProgressLine::ProgressLine(std::size_t total, std::ostream& out, bool enabled)
    : total_(total),
      out_(out),
      enabled_(enabled),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

void ProgressLine::update(std::size_t done) {
  if (!enabled_) return;
  const std::lock_guard lock(mutex_);
  const auto now = std::chrono::steady_clock::now();
  if (done < total_ && now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  const double seconds = std::chrono::duration<double>(now - start_).count();
  const double rate = seconds > 0.0 ? static_cast<double>(done) / seconds : 0.0;
  std::ostringstream line;
  line << "\r\033[K  runs " << done << '/' << total_ << "  " << std::fixed << std::setprecision(1) << rate
       << " runs/s";
  if (rate > 0.0 && done < total_)
    line << "  ~" << std::setprecision(0) << static_cast<double>(total_ - done) / rate << " s left";
  out_ << line.str() << std::flush;
  drawn_ = true;
}

void ProgressLine::finish() {
  if (!enabled_) return;
  const std::lock_guard lock(mutex_);
  if (drawn_) out_ << "\r\033[K" << std::flush;
  drawn_ = false;
}

}  // namespace imfphd::cli
