#include "boptgmm/application/run_method.h"

#include <cmath>

namespace boptgmm {

double TrialVerdict::success_rate() const {
  return counted > 0 ? static_cast<double>(successes) / counted : std::nan("");
}

TrialVerdict JudgeTrial(const std::vector<EpisodeRecord>& episodes) {
  TrialVerdict verdict;
  for (const EpisodeRecord& episode : episodes) {
    // A simulation error is not the policy's failure: it is left out.
    if (episode.reason == EpisodeStatus::kSimulationError) continue;
    ++verdict.counted;
    if (episode.success()) ++verdict.successes;
  }
  if (verdict.counted > 0) {
    verdict.fate = TrialFate::kScored;
    verdict.cost = 1.0 - static_cast<double>(verdict.successes) / verdict.counted;
  } else {
    verdict.fate = TrialFate::kUnscored;
    verdict.cost = std::nan("");
  }
  return verdict;
}

TrialVerdict InvalidTrial() {
  return TrialVerdict{.fate = TrialFate::kInvalid, .successes = 0, .counted = 0,
                      .cost = std::nan("")};
}

}  // namespace boptgmm
