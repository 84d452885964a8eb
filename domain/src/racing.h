#pragma once
// Private to FitGmm: restart racing (RestartSelection::kRace).

#include <vector>

#include "boptgmm/domain/em.h"
#include "em_run.h"

namespace boptgmm::em_internal {

// Whether FitGmm races the restarts of `options`. Racing pauses every
// restart even when all survive (same result, and it keeps that path
// exercised); a single restart has nothing to race.
bool RacesRestarts(const EmOptions& options);

// EM iterations every restart runs before the race is decided: the whole
// budget when there is no race.
int BurnInIterations(const EmOptions& options);

// Decides the race after the burn-in: ranks the restarts that ran by their
// log-likelihood (stable, so ties keep the earlier restart), resumes the
// race_survivors leaders to convergence with `run`, and clears the trace of
// every other paused restart (eliminated). A restart that already finished
// during the burn-in keeps its final value whatever its rank.
void DecideRace(EmRun& run, std::vector<RunOutcome>& runs, const EmOptions& options);

}  // namespace boptgmm::em_internal
