#include "boptgmm/infrastructure/signals.h"

#include <atomic>
#include <cerrno>
#include <cstring>
#include <string>

#include "boptgmm/domain/errors.h"

namespace boptgmm {
namespace {

// Only lock-free atomics may be touched from a signal handler.
static_assert(std::atomic<int>::is_always_lock_free);
static_assert(std::atomic<bool>::is_always_lock_free);

std::atomic<int> stop_signal{0};
std::atomic<bool> instance_alive{false};

extern "C" void HandleStopSignal(int number) {
  int none = 0;
  if (stop_signal.compare_exchange_strong(none, number)) return;
  if (number != SIGINT) return;
  // Second Ctrl-C: die as the default disposition would. The signal is
  // blocked while its handler runs, so the re-raised one is delivered (with
  // SIG_DFL) as soon as this handler returns. Both calls are async-signal-safe.
  struct sigaction default_action {};
  default_action.sa_handler = SIG_DFL;
  sigemptyset(&default_action.sa_mask);
  sigaction(SIGINT, &default_action, nullptr);
  raise(SIGINT);
}

void Install(int number, struct sigaction* previous) {
  struct sigaction action {};
  action.sa_handler = HandleStopSignal;
  sigemptyset(&action.sa_mask);
  // Block the other stop signal too, so the two handlers never nest.
  sigaddset(&action.sa_mask, SIGINT);
  sigaddset(&action.sa_mask, SIGTERM);
  action.sa_flags = SA_RESTART;
  if (sigaction(number, &action, previous) != 0) {
    throw ExternalError("cannot install a handler for signal " + std::to_string(number) + ": " +
                        std::strerror(errno));
  }
}

}  // namespace

SignalStopRequest::SignalStopRequest() {
  if (instance_alive.exchange(true)) {
    throw InvalidArgument(
        "a SignalStopRequest already exists; signal handlers are process-wide, so create one "
        "in the composition root and share it");
  }
  stop_signal.store(0);
  bool interrupt_installed = false;
  try {
    Install(SIGINT, &previous_interrupt_);
    interrupt_installed = true;
    Install(SIGTERM, &previous_terminate_);
  } catch (...) {
    if (interrupt_installed) sigaction(SIGINT, &previous_interrupt_, nullptr);
    instance_alive.store(false);
    throw;
  }
}

SignalStopRequest::~SignalStopRequest() {
  sigaction(SIGTERM, &previous_terminate_, nullptr);
  sigaction(SIGINT, &previous_interrupt_, nullptr);
  stop_signal.store(0);
  instance_alive.store(false);
}

int SignalStopRequest::signal() const noexcept { return stop_signal.load(); }

bool SignalStopRequest::DoRequested() const noexcept { return stop_signal.load() != 0; }

}  // namespace boptgmm
