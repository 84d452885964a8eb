#pragma once
/// @file
/// Open-loop integration of a GMR policy: the simplest "execution" of a skill.

#include <Eigen/Core>

#include "boptgmm/domain/gmr.h"

namespace boptgmm {

struct RolloutOptions {
  /// Integration step in seconds (> 0).
  double dt = 1e-3;
  /// Number of steps (>= 1).
  int steps = 10000;
  /// Stop early once |ṡ| stays below this (m/s) — the attractor is reached.
  /// 0 disables early stopping.
  double stop_speed = 0.0;
};

struct RolloutResult {
  /// (steps_run + 1) × |S|: the initial state then one row per step.
  Eigen::MatrixXd states;
  /// Euler steps taken (< options.steps after an early stop or divergence).
  int steps_run = 0;
  /// Final speed |ṡ| at the last row of states (m/s).
  double final_speed = 0.0;
  /// The next state would have left double range (an unstable policy or a
  /// too large dt); integration stopped at the last finite state.
  bool diverged = false;
};

/// Explicit Euler: s_{t+1} = s_t + dt · f(s_t), with one GMR workspace reused
/// for every step and the result matrix allocated up front. With stop_speed > 0
/// the integration stops, before stepping, at the first state whose speed is
/// below stop_speed.
/// @throws InvalidArgument for a wrong-size or non-finite start or bad options
///         (dt not finite and > 0, steps < 1, stop_speed negative or not finite).
RolloutResult Rollout(const GmrPolicy& policy, const Eigen::Ref<const Eigen::VectorXd>& start,
                      const RolloutOptions& options);

}  // namespace boptgmm
