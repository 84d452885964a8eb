#pragma once
/// @file
/// Robots driven over Cyclone DDS behind the Environment port (the optimiser
/// side of docs/robots.md): one robot cell per namespace, each serving the
/// topics `rt/<namespace>/<name>`. Cyclone DDS stays private to the adapter.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "boptgmm/application/ports/environment.h"
#include "boptgmm/domain/errors.h"

namespace boptgmm {

/// A robot over DDS did not answer, answered with the wrong parameters or
/// types, refused a reset, or DDS itself failed. The message names the
/// domain, the topic (with its type) and the namespace involved.
class DdsRobotError : public EnvironmentUnavailable {
 public:
  using EnvironmentUnavailable::EnvironmentUnavailable;
};

/// The last part of each topic name, `rt/<namespace>/<name>`: a lab whose
/// driver uses other names (a ROS 2 remapping) sets them here. Each must be
/// a ROS 2 name: tokens of letters, digits and '_' (not starting with a
/// digit) separated by single '/'.
struct DdsTopicNames {
  std::string cmd_twist = "cmd_twist";
  std::string ee_pose = "ee_pose";
  std::string wrench = "wrench";
  std::string episode_state = "episode_state";
  std::string reset_request = "reset_request";
  std::string reset_reply = "reset_reply";
  std::string robot_status = "robot_status";
  std::string heartbeat = "heartbeat";
};

/// Timing of the control loop, for benchmarks: when a DdsRobotConfig points
/// at one, each Step appends a sample while `samples` has spare capacity
/// (reserve it first: the loop never grows it). One environment at a time.
struct DdsLoopTimings {
  struct Sample {
    /// The answered state's header stamp (robot clock, ns).
    std::int64_t stamp_ns = 0;
    /// When the waitset woke with that complete state (steady clock, ns).
    std::int64_t arrival_ns = 0;
    /// When the command's dds_write returned (steady clock, ns).
    std::int64_t written_ns = 0;
  };
  std::vector<Sample> samples;
};

/// Where the robots are and how long to wait for them.
struct DdsRobotConfig {
  /// The DDS domain (0-232), as ROS_DOMAIN_ID.
  int domain_id = 0;
  /// One robot cell per namespace (ROS 2 namespace without the leading '/',
  /// e.g. "cell1" or "lab/arm2"); at least one, no two alike.
  std::vector<std::string> namespaces = {"robot"};
  DdsTopicNames topics;
  /// Configure waits this long for a live robot_status (> 0).
  std::chrono::duration<double> robot_timeout{10.0};
  /// During an episode, a state older than this aborts it (> 0; at least
  /// one control period). 0.15 s is 4.5 periods at 30 Hz.
  std::chrono::duration<double> state_timeout{0.15};
  /// How long a reset may take, a person included (> 0).
  std::chrono::duration<double> reset_timeout{60.0};
  /// Cyclone DDS configuration: a URI ("file:///etc/cyclone.xml") or the XML
  /// itself ("<CycloneDDS>...</CycloneDDS>"); empty uses CYCLONEDDS_URI or
  /// Cyclone's defaults.
  std::string cyclone_config;
  /// What the robot must report (task name, horizon, control period,
  /// success threshold and unit); Configure refuses a robot that differs.
  /// simulation_substeps, scene_reset_by_operator and halt_on_stop are not
  /// checked: the factory sets them (0, the flag below, true).
  EnvironmentInfo expected;
  /// A person resets the scene before every episode (a real cell).
  bool scene_reset_by_operator = false;
  /// Written in every heartbeat, for the robot's log.
  std::string controller_name = "bopt-gmm";
  /// Not owned; null (the default) records nothing.
  DdsLoopTimings* timings = nullptr;

  /// True when usable; otherwise writes which field is wrong, with its
  /// value, into *error (if not null).
  bool IsValid(std::string* error) const;
};

/// A factory of one environment per robot cell: Create(cell) connects to
/// namespaces[cell % namespaces.size()] (a DDS participant of its own, so an
/// environment made after a lost robot reconnects from scratch), checks the
/// robot (Configure) and starts the heartbeat (Activate). cells() is the
/// number of namespaces. Environments of different cells may run
/// concurrently; two of the same cell must not.
///
/// Each Step writes the command stamped with the state sample it answers
/// and waits for the next complete sample; a stale stream, a fault, a lost
/// robot, a non-finite value or a Halt ends the episode as kAborted with a
/// message that says which (and commands zero velocity).
/// @throws InvalidArgument when the config is not valid (IsValid).
/// Nothing is connected until Create.
std::unique_ptr<EnvironmentFactory> MakeDdsEnvironmentFactory(const DdsRobotConfig& config);

}  // namespace boptgmm
