#pragma once
// How a success sensor's verdicts compare with the environment's own
// progress joint over evaluated episodes: the check of a rehearsal on the
// simulation (or on a simulated robot), where the joint is the ground truth
// the sensor never reads.

#include <cstddef>
#include <vector>

#include "boptgmm/application/episodes.h"

namespace boptgmm {

struct SensorAgreement {
  /// Episodes the sensor judged: not aborted, not a simulation error, with a
  /// finite measured progress.
  int judged = 0;
  /// Judged episodes without a joint reading (a non-finite final_progress:
  /// a real robot that cannot measure its joint). They are not compared.
  int without_joint = 0;
  /// Judged episodes compared with the joint, and how they came out.
  int compared = 0;
  int agree = 0;
  /// The sensor said success, the joint ended below the threshold.
  int false_successes = 0;
  /// The sensor said failure, the joint reached the threshold.
  int missed_successes = 0;
  /// measured − joint progress (m or rad), per compared episode.
  std::vector<double> errors;
  /// Indices into the summary's outcomes of the compared episodes whose
  /// verdicts differ, in order.
  std::vector<std::size_t> disagreements;

  /// Median of `errors`; NaN when there are none.
  double ErrorMedian() const;
  /// The q-quantile (0 < q ≤ 1, nearest rank) of |errors|; NaN when none.
  double AbsErrorQuantile(double q) const;
};

/// Compares the verdicts in `summary` with `joint_threshold` applied to each
/// episode's final_progress.
SensorAgreement CompareWithJoint(const EvaluationSummary& summary, double joint_threshold);

}  // namespace boptgmm
