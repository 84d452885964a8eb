#include "racing.h"

#include <algorithm>
#include <cstddef>
#include <vector>

namespace boptgmm::em_internal {

bool RacesRestarts(const EmOptions& options) {
  return options.restart_selection == RestartSelection::kRace && options.n_init > 1;
}

int BurnInIterations(const EmOptions& options) {
  return RacesRestarts(options) ? std::min(options.race_iterations, options.max_iter)
                                : options.max_iter;
}

void DecideRace(EmRun& run, std::vector<RunOutcome>& runs, const EmOptions& options) {
  std::vector<int> order;
  for (int r = 0; r < options.n_init; ++r) {
    if (!runs[static_cast<std::size_t>(r)].trace.empty()) order.push_back(r);
  }
  std::stable_sort(order.begin(), order.end(), [&runs](int a, int b) {
    return runs[static_cast<std::size_t>(a)].trace.back() >
           runs[static_cast<std::size_t>(b)].trace.back();
  });
  for (std::size_t rank = 0; rank < order.size(); ++rank) {
    RunOutcome& outcome = runs[static_cast<std::size_t>(order[rank])];
    if (rank < static_cast<std::size_t>(options.race_survivors)) {
      run.Resume(outcome, options.max_iter);
    } else if (!outcome.finished) {
      outcome.trace.clear();  // eliminated
    }
  }
}

}  // namespace boptgmm::em_internal
