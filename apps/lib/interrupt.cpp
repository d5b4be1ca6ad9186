#include "interrupt.hpp"

#include <csignal>

namespace imfphd::cli {
namespace {
// Lock-free atomics are safe to touch from a signal handler.
std::atomic<bool> g_requested{false};
std::atomic<int> g_signal{0};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free);

struct sigaction g_previous_int {};
struct sigaction g_previous_term {};

extern "C" void on_signal(int sig) {
  g_signal.store(sig);
  g_requested.store(true);
}
}  // namespace

InterruptGuard::InterruptGuard() {
  g_requested.store(false);
  g_signal.store(0);
  struct sigaction action {};
  action.sa_handler = on_signal;
  sigemptyset(&action.sa_mask);
  // Restart interrupted system calls, so a second Ctrl-C does not make a file write fail.
  action.sa_flags = SA_RESTART;
  sigaction(SIGINT, &action, &g_previous_int);
  sigaction(SIGTERM, &action, &g_previous_term);
}

InterruptGuard::~InterruptGuard() {
  sigaction(SIGINT, &g_previous_int, nullptr);
  sigaction(SIGTERM, &g_previous_term, nullptr);
}

const std::atomic<bool>& InterruptGuard::flag() {
  return g_requested;
}

int InterruptGuard::signal_number() {
  return g_signal.load();
}

}  // namespace imfphd::cli
