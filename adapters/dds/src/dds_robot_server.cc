#include "boptgmm/adapters/dds/dds_robot_server.h"

#include <cmath>
#include <string>

#include "dds_entities.h"

namespace boptgmm {
namespace {

constexpr std::size_t kMaxFaults = 8;
constexpr std::uint32_t kMaxFaultMilliseconds = 3'600'000;

}  // namespace

const char* ToString(DdsRobotMode mode) {
  return mode == DdsRobotMode::kRealTime ? "real-time" : "lock-step";
}

bool DdsRobotServerConfig::IsValid(std::string* error) const {
  const auto fail = [error](const std::string& why) {
    if (error != nullptr) *error = why;
    return false;
  };
  if (domain_id < 0 || domain_id > 232) {
    return fail("domain_id must be in 0..232, got " + std::to_string(domain_id));
  }
  if (!dds::IsValidNamespace(robot_namespace, error)) return false;
  if (mode != DdsRobotMode::kRealTime && mode != DdsRobotMode::kLockStep) {
    return fail("mode must be real-time or lock-step, got " +
                std::to_string(static_cast<int>(mode)));
  }
  if (!(time_scale > 0.0 && time_scale <= 100.0)) {
    return fail("time_scale must be in (0, 100], got " + std::to_string(time_scale));
  }
  if (!(watchdog.count() > 0.0) || !std::isfinite(watchdog.count())) {
    return fail("watchdog must be finite and > 0 s, got " + std::to_string(watchdog.count()));
  }
  if (faults.size() > kMaxFaults) {
    return fail("at most " + std::to_string(kMaxFaults) + " faults, got " +
                std::to_string(faults.size()));
  }
  for (std::size_t i = 0; i < faults.size(); ++i) {
    const RobotFaultInjection& fault = faults[i];
    const auto kind = static_cast<int>(fault.kind);
    if (kind < 1 || kind > 6) {
      return fail("faults[" + std::to_string(i) + "].kind must be 1..6, got " +
                  std::to_string(kind));
    }
    if (fault.duration_ms > kMaxFaultMilliseconds) {
      return fail("faults[" + std::to_string(i) + "].duration_ms must be <= " +
                  std::to_string(kMaxFaultMilliseconds) + ", got " +
                  std::to_string(fault.duration_ms));
    }
  }
  return true;
}

}  // namespace boptgmm
