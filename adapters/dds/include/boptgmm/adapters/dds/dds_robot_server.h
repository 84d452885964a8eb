#pragma once
/// @file
/// The robot side of the DDS robot protocol (docs/robots.md): serves one
/// Environment — the MuJoCo simulation in bopt-gmm-simbot — over the
/// protocol's topics, as a robot driver would. Cyclone DDS stays private.

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "boptgmm/adapters/dds/dds_error.h"
#include "boptgmm/application/ports/environment.h"
#include "boptgmm/application/ports/run_events.h"

namespace boptgmm {

/// How the served robot steps.
enum class DdsRobotMode {
  /// On its own clock at the control rate with the newest command (zero
  /// velocity when it is older than the watchdog), as a robot does.
  kRealTime,
  /// Once per command whose stamp equals the newest state's stamp: a run is
  /// deterministic.
  kLockStep,
};

/// "real-time" or "lock-step".
const char* ToString(DdsRobotMode mode);

/// The fault kinds of the protocol's fault_injection topic (same numbers).
enum class RobotFaultKind : std::uint8_t {
  /// Publish no state for duration_ms (stepping goes on in real time).
  kDropState = 1,
  /// Stop stepping and publishing state (status stays alive), for
  /// duration_ms, or until cleared when 0.
  kFreeze = 2,
  /// End the process at once (_exit(3)), as a crash would.
  kExit = 3,
  /// Apply every command duration_ms after it arrived (0 stops delaying).
  kDelayCommands = 4,
  /// Report a fault status with `message`; a running episode ends with
  /// status 5 and resets are refused until cleared.
  kFaultStatus = 5,
  /// Undo every fault above.
  kClear = 6,
};

/// One fault to inject after `after_steps` more control steps (0 = now).
struct RobotFaultInjection {
  RobotFaultKind kind = RobotFaultKind::kFaultStatus;
  std::uint32_t duration_ms = 0;
  std::uint32_t after_steps = 0;
  std::string message;
};

/// Configuration of ServeEnvironmentOverDds.
struct DdsRobotServerConfig {
  /// DDS domain id, 0..232.
  int domain_id = 0;
  /// ROS 2 namespace of the topics ("cell1" → rt/cell1/ee_pose); "" is the
  /// root. Letters, digits, '_' and '/' (dds IsValidNamespace rules).
  std::string robot_namespace = "robot";
  DdsRobotMode mode = DdsRobotMode::kLockStep;
  /// Real-time mode only: the robot clock runs this many times faster than
  /// the wall clock (> 0, <= 100), so tests can run real time faster than
  /// the control rate; stamps, the watchdog and the period are robot time.
  double time_scale = 1.0;
  /// Real-time mode: zero velocity once the newest command is older than
  /// this (robot time, > 0 and finite).
  std::chrono::duration<double> watchdog{0.2};
  /// Cyclone configuration: a URI ("file:///path/cyclone.xml") or XML text
  /// ("<CycloneDDS>..."); empty uses Cyclone's defaults (CYCLONEDDS_URI).
  std::string dds_config;
  /// Faults to inject from the start (as if received on fault_injection).
  /// At most 8; durations <= 3600000 ms.
  std::vector<RobotFaultInjection> faults;

  /// True when every field is in range; otherwise false with the field, its
  /// value and the allowed range in *error (may be null).
  bool IsValid(std::string* error) const;
};

/// What a server did until it stopped.
struct DdsRobotServerSummary {
  /// Resets answered with accepted = true / false.
  std::uint64_t resets_accepted = 0;
  std::uint64_t resets_refused = 0;
  /// Control steps executed (Environment::Step calls).
  std::uint64_t steps = 0;
  /// Lock-step commands whose stamp was not the newest state's (ignored).
  std::uint64_t commands_ignored = 0;
  /// Times the server's loop woke up (data, a tick, a timeout): a few per
  /// step, never a spin.
  std::uint64_t wakeups = 0;
};

/// Serves `environment` (active or not; Reset activates it) over the
/// protocol in config.robot_namespace until `stop` is requested: answers
/// reset requests for environment.info().name, publishes state, executes
/// commands, reports robot_status at 2 Hz and on change, watches the
/// controller's heartbeat and applies injected faults. Calls `on_ready`
/// (when set) once every topic exists. Polls `stop` at least every 50 ms;
/// on stop it commands nothing more and ends a running episode with
/// status 5 "robot server stopped". A reset the environment cannot do (it
/// throws) is answered accepted = false with its message.
/// @throws InvalidArgument for an invalid config (IsValid).
/// @throws DdsError when a DDS entity cannot be created (the message names
///         the topic and domain); nothing is served then.
DdsRobotServerSummary ServeEnvironmentOverDds(const DdsRobotServerConfig& config,
                                              Environment& environment, const StopRequest& stop,
                                              const std::function<void()>& on_ready = {});

}  // namespace boptgmm
