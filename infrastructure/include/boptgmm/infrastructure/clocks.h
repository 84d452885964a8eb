#pragma once
/// @file
/// The real clock behind the Clock port.

#include <chrono>
#include <string>

#include "boptgmm/application/ports/run_events.h"

namespace boptgmm {

/// Monotonic time from std::chrono::steady_clock, measured from the clock's
/// construction; wall time from std::chrono::system_clock. Thread-safe. Not
/// copyable or movable (the port forbids it).
class SystemClock final : public Clock {
 public:
  SystemClock();

 private:
  std::chrono::duration<double> DoMonotonic() const override;
  std::string DoUtcTimestamp() const override;

  std::chrono::steady_clock::time_point origin_;
};

/// ISO 8601 UTC to whole seconds (truncated towards the past), e.g.
/// "2026-12-14T07:00:00Z". Thread-safe (gmtime_r).
std::string FormatUtcSeconds(std::chrono::system_clock::time_point time);

}  // namespace boptgmm
