#include "boptgmm/application/sensor_agreement.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace boptgmm {

SensorAgreement CompareWithJoint(const EvaluationSummary& summary, double joint_threshold) {
  SensorAgreement agreement;
  for (std::size_t i = 0; i < summary.outcomes.size(); ++i) {
    const EpisodeOutcome& outcome = summary.outcomes[i];
    if (outcome.reason == EpisodeStatus::kAborted || outcome.reason == EpisodeStatus::kSimulationError ||
        !std::isfinite(outcome.measured_progress)) {
      continue;
    }
    ++agreement.judged;
    if (!std::isfinite(outcome.final_progress)) {
      ++agreement.without_joint;
      continue;
    }
    ++agreement.compared;
    const bool joint_success = outcome.final_progress >= joint_threshold;
    if (joint_success == outcome.success()) {
      ++agreement.agree;
    } else {
      ++(outcome.success() ? agreement.false_successes : agreement.missed_successes);
      agreement.disagreements.push_back(i);
    }
    agreement.errors.push_back(outcome.measured_progress - outcome.final_progress);
  }
  return agreement;
}

double SensorAgreement::ErrorMedian() const {
  if (errors.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::vector<double> sorted = errors;
  std::sort(sorted.begin(), sorted.end());
  const std::size_t n = sorted.size();
  return n % 2 == 1 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
}

double SensorAgreement::AbsErrorQuantile(double q) const {
  if (errors.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::vector<double> magnitudes;
  magnitudes.reserve(errors.size());
  for (const double e : errors) magnitudes.push_back(std::abs(e));
  std::sort(magnitudes.begin(), magnitudes.end());
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(magnitudes.size())));
  return magnitudes[std::clamp<std::size_t>(rank, 1, magnitudes.size()) - 1];
}

}  // namespace boptgmm
