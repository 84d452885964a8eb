#include "boptgmm/infrastructure/clocks.h"

#include <ctime>

namespace boptgmm {

SystemClock::SystemClock() : origin_(std::chrono::steady_clock::now()) {}

std::chrono::duration<double> SystemClock::DoMonotonic() const {
  return std::chrono::steady_clock::now() - origin_;
}

std::string SystemClock::DoUtcTimestamp() const {
  return FormatUtcSeconds(std::chrono::system_clock::now());
}

std::string FormatUtcSeconds(std::chrono::system_clock::time_point time) {
  using namespace std::chrono;
  // floor, so a time just before 1970 gives 23:59:59 of the day before.
  const auto since_epoch = floor<seconds>(time.time_since_epoch());
  const std::time_t t = static_cast<std::time_t>(since_epoch.count());
  std::tm utc{};
  gmtime_r(&t, &utc);
  char buffer[40];
  const std::size_t n = std::strftime(buffer, sizeof(buffer), "%Y-%m-%dT%H:%M:%SZ", &utc);
  return std::string(buffer, n);
}

}  // namespace boptgmm
