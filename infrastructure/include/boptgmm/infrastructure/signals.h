#pragma once
/// @file
/// Ctrl-C and SIGTERM as a StopRequest, so a run finishes its episode, stores
/// it and exits instead of dying mid-write.

#include <signal.h>

#include "boptgmm/application/ports/run_events.h"

namespace boptgmm {

/// Installs handlers for SIGINT and SIGTERM (sigaction, SA_RESTART so blocking
/// calls are not cut short with EINTR) while it lives, and restores the
/// handlers that were there before when destroyed.
///
/// The handler only records the signal in a lock-free atomic, so it is
/// async-signal-safe; the use-case polls requested() between episodes.
/// Escape hatch: a SIGINT that arrives while a stop is already pending (the
/// user pressed Ctrl-C twice, e.g. because a robot hangs) restores the
/// default disposition and re-raises, so the process dies at once as if no
/// handler had been installed. A repeated SIGTERM is absorbed (a supervisor
/// that wants the process dead sends SIGKILL).
///
/// Signal dispositions are process-wide, so only one instance may exist at a
/// time. Not copyable or movable.
class SignalStopRequest final : public StopRequest {
 public:
  /// @throws InvalidArgument if another SignalStopRequest is alive.
  /// @throws ExternalError if sigaction fails.
  SignalStopRequest();
  ~SignalStopRequest() override;

  /// The signal that requested the stop (SIGINT or SIGTERM), 0 if none yet.
  int signal() const noexcept;

 private:
  bool DoRequested() const noexcept override;

  struct sigaction previous_interrupt_ {};
  struct sigaction previous_terminate_ {};
};

}  // namespace boptgmm
