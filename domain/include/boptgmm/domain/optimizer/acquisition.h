#pragma once
/// @file
/// Cost encoding and expected improvement, as SMAC3 computes them, plus a
/// numerically stable log-EI.

#include <Eigen/Core>

namespace boptgmm {

/// SMAC's log-scaled cost encoding: m0 = 2·y_min − p5(y) − 1e-10,
/// y' = ln((y − m0) / (y_max − m0)), with p5 the 5th percentile (linear
/// interpolation, as numpy's default). Results are ≤ 0, with y_max ↦ 0.
/// y − m0 is evaluated as (y − y_min) + (p5 − y_min) + 1e-10 so that large
/// costs cannot absorb the 1e-10 and give ln 0. All-equal costs (including a
/// single cost) map to 0.
/// @throws InvalidArgument for an empty or non-finite vector.
Eigen::VectorXd EncodeCostsLogScaled(const Eigen::VectorXd& costs);

/// Which acquisition function ranks candidates.
enum class AcquisitionKind {
  /// SMAC's EI with log = True: e^η Φ(v) − e^(μ + σ²/2) Φ(v − σ), v = (η − μ)/σ;
  /// 0 where σ = 0. Ranks by the EI value (which underflows to 0 far from η).
  kExpectedImprovementLog,
  /// log of the same quantity, computed without underflow (see
  /// LogExpectedImprovementLog): ranks identically where EI is positive and
  /// still discriminates where EI underflows.
  kLogExpectedImprovementLog,
};

/// SMAC's log-EI value for a predicted log-cost mean μ and standard deviation σ
/// (of the log cost) given the incumbent's predicted log cost η: the expected
/// improvement of the cost e^Y, Y ~ N(μ, σ²), over e^η. ≥ 0; exactly 0 for
/// σ = 0, as in SMAC; underflows to 0 roughly where (μ − η)/σ > 38.
/// @throws InvalidArgument for non-finite arguments or stddev < 0.
double ExpectedImprovementLog(double eta, double mean, double stddev);

/// ln(ExpectedImprovementLog(eta, mean, stddev)) for stddev > 0, computed in
/// log space (continued fractions for the Mills ratio in the lower tail, a
/// series in σ where σ(1 + |v|) < 1e-3): error ≤ ~1e-11 · max(1, |ln EI|)
/// against 400-digit references for stddev ≥ 1e-6, and finite, smooth and
/// monotone (decreasing in mean) far beyond where EI underflows; −∞ only
/// where ((eta − mean)/stddev)² overflows (|v| > ~1e154).
/// At stddev = 0 it returns the σ → 0 limit ln(e^η − e^μ) for mean < eta and
/// −∞ for mean ≥ eta (unlike EI, which SMAC sets to 0 at σ = 0).
/// @throws InvalidArgument for non-finite arguments or stddev < 0.
double LogExpectedImprovementLog(double eta, double mean, double stddev);

/// The score the maximiser maximises for `kind` (EI or log-EI).
/// @throws InvalidArgument as the selected function does.
double AcquisitionScore(AcquisitionKind kind, double eta, double mean, double stddev);

}  // namespace boptgmm
