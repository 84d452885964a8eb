#pragma once
/// @file
/// Demonstrations and the training rows [s, ṡ] built from them.

#include <optional>
#include <vector>

#include <Eigen/Core>

namespace boptgmm {

/// One demonstrated trajectory in the object frame.
struct Demonstration {
  /// Sample times in seconds, strictly increasing (demos are typically
  /// recorded at 30 Hz).
  Eigen::VectorXd times;
  /// One row per sample: the state s (metres), |S| columns.
  Eigen::MatrixXd positions;
  /// Optional recorded velocities ṡ (m/s), same shape as positions. When
  /// absent they are estimated by finite differences of positions.
  std::optional<Eigen::MatrixXd> velocities;
};

/// How velocities are estimated when a demonstration carries none.
enum class VelocityEstimate {
  /// (x_t − x_{t−1}) / (t_t − t_{t−1}); the first sample is dropped. This is
  /// what the reference implementation does.
  kBackwardDifference,
  /// (x_{t+1} − x_{t−1}) / (t_{t+1} − t_{t−1}) for inner samples, one-sided at
  /// the ends; keeps every sample.
  kCentralDifference,
};

/// Options for BuildTrainingRows.
struct TrainingRowOptions {
  VelocityEstimate velocity_estimate = VelocityEstimate::kBackwardDifference;
};

/// Stacks all demonstrations, in order, into an N × 2|S| matrix of rows [s, ṡ].
/// A demonstration with recorded velocities contributes every sample as is
/// (no differencing, so `velocity_estimate` does not apply to it); otherwise
/// velocities are estimated per `options` (backward differences drop its first
/// sample). |S| is taken from demonstration 0.
/// @throws InvalidArgument naming the demonstration and sample when the list
///         is empty, shapes disagree, times are not strictly increasing, a value
///         is not finite (or a difference quotient overflows), or a demo is too
///         short: < 2 samples to difference, < 1 with recorded velocities.
Eigen::MatrixXd BuildTrainingRows(const std::vector<Demonstration>& demonstrations,
                                  const TrainingRowOptions& options = {});

}  // namespace boptgmm
