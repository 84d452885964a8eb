#pragma once
/// @file
/// Synthetic demonstrations: human-like reaching motions that converge on an
/// attractor at the object-frame origin. For the quickstart and for tests.

#include <cstdint>
#include <memory>
#include <string>

#include <Eigen/Core>

#include "boptgmm/application/ports/demo_source.h"

namespace boptgmm {

/// How the demonstrations are generated. Each demo starts at a point drawn
/// uniformly in [start_box_min, start_box_max] (metres, object frame), already
/// moving, and comes to rest at the origin along a curved path (a quadratic
/// Bézier curve whose end tangent is approach_axis) with a minimum-jerk speed
/// profile, sampled at sample_rate_hz, plus white position jitter. Velocities
/// are not recorded; fitting estimates them from positions.
struct SyntheticDemoConfig {
  /// Number of demonstrations (>= 1).
  int num_demos = 10;
  /// Demo i draws from its own stream DeriveSeed(seed, i), so the first demos
  /// do not change when num_demos grows.
  std::uint64_t seed = 0;
  /// Sampling rate (> 0); 30 Hz like the reference recordings.
  double sample_rate_hz = 30.0;
  /// Each demo's duration is drawn uniformly in [min, max] seconds (0 < min <= max).
  double min_duration_s = 2.5;
  double max_duration_s = 3.5;
  /// Box of start positions (min <= max component-wise), metres.
  Eigen::Vector3d start_box_min = Eigen::Vector3d(0.20, -0.06, 0.10);
  Eigen::Vector3d start_box_max = Eigen::Vector3d(0.30, 0.06, 0.18);
  /// Direction (object frame, need not be unit, non-zero) along which every
  /// path finally approaches the origin.
  Eigen::Vector3d approach_axis = Eigen::Vector3d(1.0, 0.0, 0.0);
  /// How far out along approach_axis the path's Bézier control point lies, as
  /// a fraction of the start distance; each demo draws [0.75, 1.25] × this
  /// (>= 0; 0 gives straight lines).
  double approach_fraction = 0.5;
  /// Standard deviation of the per-sample position jitter, metres (>= 0).
  double jitter_m = 2e-4;
  /// Fraction of the minimum-jerk motion already done when the recording
  /// starts, in [0, 1): with 0 every demo starts at rest.
  double start_phase = 0.3;

  /// True when every field is in range; otherwise writes why into *error.
  bool IsValid(std::string* error) const;
};

/// A DemoSource that generates the demonstrations at each Load(); the same
/// config gives bit-identical demonstrations.
/// @throws InvalidArgument when !config.IsValid().
std::unique_ptr<DemoSource> MakeSyntheticDemoSource(const SyntheticDemoConfig& config);

}  // namespace boptgmm
