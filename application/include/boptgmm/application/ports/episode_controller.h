#pragma once
/// @file
/// The port for whatever decides the commanded velocity during an episode: a
/// learned GMR policy, a scripted demonstrator, a teleoperation device.

#include <cstdint>

#include <Eigen/Core>

#include "boptgmm/application/ports/environment.h"

namespace boptgmm {

/// Turns observations into end-effector velocity commands, one episode at a
/// time. Not copyable or movable; one instance per thread.
class EpisodeController {
 public:
  virtual ~EpisodeController() = default;
  EpisodeController(const EpisodeController&) = delete;
  EpisodeController& operator=(const EpisodeController&) = delete;
  EpisodeController(EpisodeController&&) = delete;
  EpisodeController& operator=(EpisodeController&&) = delete;

  /// Prepares for a new episode. Everything random about the controller's
  /// behaviour in that episode must come from `episode_seed`, so an episode is
  /// reproducible from its seed alone.
  void Begin(std::uint64_t episode_seed, const Observation& initial) {
    DoBegin(episode_seed, initial);
  }

  /// The velocity to command now (m/s, object frame). Real-time safe: no
  /// allocation, never throws; may return non-finite values, which the
  /// environment reports as a simulation error.
  Eigen::Vector3d Command(const Observation& observation) noexcept {
    return DoCommand(observation);
  }

 protected:
  EpisodeController() = default;

 private:
  virtual void DoBegin(std::uint64_t episode_seed, const Observation& initial) = 0;
  virtual Eigen::Vector3d DoCommand(const Observation& observation) noexcept = 0;
};

}  // namespace boptgmm
