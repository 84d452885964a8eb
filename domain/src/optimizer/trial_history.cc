#include "boptgmm/domain/optimizer/trial_history.h"

#include <algorithm>
#include <utility>

#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/optimizer/acquisition.h"

namespace boptgmm {

void TrialHistory::Add(Trial trial) {
  // N × D copies per trial are microseconds at the sizes BO runs at.
  const Eigen::Index n = unit_points_.rows();
  unit_points_.conservativeResize(n + 1, dims_);
  unit_points_.row(n) = trial.unit.transpose();
  if (!trial.failed) {
    ++num_valid_;
    best_cost_ = std::min(best_cost_, trial.cost);
    worst_cost_ = std::max(worst_cost_, trial.cost);
  }
  trials_.push_back(std::move(trial));
}

Eigen::VectorXd TrialHistory::ModelCosts(const std::optional<double>& failure_cost) const {
  const double fallback = failure_cost.has_value() ? *failure_cost
                          : num_valid_ > 0        ? worst_cost_
                                                  : 0.0;
  Eigen::VectorXd costs(size());
  for (int i = 0; i < size(); ++i) costs[i] = trials_[i].failed ? fallback : trials_[i].cost;
  return costs;
}

Surrogate FitSurrogate(const TrialHistory& history, const std::optional<double>& failure_cost,
                       const RandomForestOptions& options, std::uint64_t seed) {
  if (history.empty()) throw InvalidArgument("FitSurrogate: the history is empty");
  RandomEngine rng(seed);
  Eigen::VectorXd encoded = EncodeCostsLogScaled(history.ModelCosts(failure_cost));
  RandomForest forest = RandomForest::Fit(history.unit_points(), encoded, options, rng);
  Eigen::VectorXd means;
  Eigen::VectorXd variances;
  forest.PredictMany(history.unit_points(), &means, &variances);
  Eigen::Index best = 0;
  for (Eigen::Index i = 1; i < means.size(); ++i) {
    if (means[i] < means[best]) best = i;
  }
  const double eta = means[best];
  return Surrogate{std::move(forest), std::move(encoded), std::move(means), eta,
                   static_cast<int>(best)};
}

}  // namespace boptgmm
