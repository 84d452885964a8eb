#pragma once
/// @file
/// Which evaluated point the optimiser recommends (SMAC's "incumbent").
///
/// SMAC recommends the lowest observed cost. With noisy costs, such as the
/// success fraction of 8 episodes, that is a lucky draw more often than a
/// good point, so the default rule here is a Beta-binomial lower bound that
/// treats the default point (the base policy) as the reference: another point
/// is recommended only when the evidence says it is better.

#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "boptgmm/domain/optimizer/search_space.h"
#include "boptgmm/domain/optimizer/trial_history.h"

namespace boptgmm {

/// How the recommendation is chosen among the evaluated points. Trials at
/// bit-identical points are pooled; failed points are never recommended.
enum class RecommendationRule {
  /// SMAC's rule: the lowest observed (mean) cost; a tie keeps the current
  /// recommendation, a strictly lower cost replaces it.
  kLowestObservedCost,
  /// The lowest surrogate-predicted cost among evaluated points (the forest
  /// pools neighbouring evaluations); ties keep the current recommendation.
  kLowestPredictedCost,
  /// For costs that are failure fractions, cost = cost_scale·(1 − k/n) with k
  /// successes in n = episodes_per_trial episodes. The default point scores
  /// its posterior mean success rate p_d = (k + 1)/(n + 2); every other point
  /// scores the lower `confidence` bound of its success rate under a Beta
  /// prior with mean p_d worth `prior_strength` episodes. The highest score
  /// wins; ties keep the current recommendation. So the recommendation leaves
  /// the default point only when a point is better with that confidence.
  kSuccessLowerBound,
};

/// Settings of the recommendation rule.
struct RecommendationOptions {
  RecommendationRule rule = RecommendationRule::kSuccessLowerBound;
  /// kSuccessLowerBound: the cost of a trial with no success (> 0); costs
  /// must lie in [0, cost_scale].
  double cost_scale = 1.0;
  /// kSuccessLowerBound: episodes behind one trial's cost (≥ 1).
  int episodes_per_trial = 8;
  /// kSuccessLowerBound: weight, in episodes, of the prior that centres every
  /// point's success rate on the default point's (> 0).
  double prior_strength = 16.0;
  /// kSuccessLowerBound: one-sided confidence of the lower bound, in (0, 1).
  double confidence = 0.95;
  /// kSuccessLowerBound: a point is a challenger worth re-evaluating when its
  /// success rate exceeds the recommendation's score with this posterior
  /// probability (0.5: its posterior median is higher), in (0, 1).
  double challenger_probability = 0.5;
  /// kSuccessLowerBound: a challenger is re-evaluated at most until it has
  /// this many trials (≥ 1).
  int max_trials_per_point = 4;

  bool IsValid(std::string* error) const;
};

/// The recommended point and the evidence behind it.
struct Recommendation {
  /// The point in box units.
  Eigen::VectorXd x;
  /// The same point in the unit cube.
  Eigen::VectorXd unit;
  /// Index of the first trial at this point; −1 while nothing valid has been
  /// told (the recommendation is then the default point).
  int trial = -1;
  /// Told trials at this point.
  int evaluations = 0;
  /// Their mean observed cost (NaN without trials).
  double mean_cost = 0.0;
  /// The rule's figure for this point: the mean cost (kLowestObservedCost),
  /// the predicted encoded log cost (kLowestPredictedCost), or the success
  /// rate's score described at kSuccessLowerBound. NaN without trials.
  double score = 0.0;
};

/// An evaluated point that might beat the recommendation if evaluated again
/// (SMAC's intensification, for noisy costs).
struct Challenger {
  /// The point in box units (bit-identical to its first trial's).
  Eigen::VectorXd x;
  /// Index of its first trial.
  int trial = 0;
  /// Trials at this point so far.
  int evaluations = 0;
  /// Posterior mean success rate.
  double posterior_mean = 0.0;
};

/// Tracks the recommendation as trials arrive. Its state is a function of the
/// history it was shown (ties depend on the order, which is the history's).
/// Copyable.
class Recommender {
 public:
  /// Starts at the space's default point.
  /// @throws InvalidArgument for invalid options.
  Recommender(const SearchSpace& space, RecommendationOptions options);

  const RecommendationOptions& options() const { return options_; }
  /// Whether the rule needs the surrogate in Update.
  bool needs_surrogate() const { return options_.rule == RecommendationRule::kLowestPredictedCost; }

  /// Throws InvalidArgument if `cost` is not acceptable to the rule (outside
  /// [0, cost_scale] for kSuccessLowerBound). Finite-ness is checked by the caller.
  void CheckCost(double cost) const;

  /// Takes in the trials of `history` not seen yet and recomputes the
  /// recommendation. `surrogate` must be the surrogate of the whole history
  /// when needs_surrogate(), else may be null.
  /// @return whether the recommended point changed.
  bool Update(const TrialHistory& history, const Surrogate* surrogate);

  const Recommendation& current() const { return current_; }
  /// The most promising challenger (kSuccessLowerBound only): the point with
  /// the highest posterior mean among those that exceed the recommendation's
  /// score with probability ≥ challenger_probability and have fewer than
  /// max_trials_per_point trials. Empty if there is none.
  const std::optional<Challenger>& challenger() const { return challenger_; }
  /// Trials at points that had been evaluated before (re-evaluations).
  int repeated_trials() const { return repeated_trials_; }
  /// For every trial seen, the index of the trial that was recommended just
  /// before it arrived (−1: the default point, unevaluated). A function of
  /// the history, so strategies may replay their state from it.
  const std::vector<int>& recommended_before() const { return recommended_before_; }

 private:
  // The trials at one unique point.
  struct Group {
    int first_trial = 0;
    int count = 0;
    double cost_sum = 0.0;
    bool failed = false;
    // Beta quantiles cost microseconds each and most groups do not change
    // between trials: they are kept for the (count, anchor rate) they were
    // computed for.
    int cached_count = -1;
    double cached_anchor = 0.0;
    double cached_bound = 0.0;
    double cached_challenge = 0.0;
  };

  double Score(int group_index, const Surrogate* surrogate, double anchor_rate);
  // Fills the group's cached lower bound and challenger quantile.
  void RefreshQuantiles(Group* group, double anchor_rate) const;
  void UpdateChallenger(const TrialHistory& history, double anchor_rate, int recommended,
                        double recommended_score);

  Eigen::VectorXd default_x_;
  Eigen::VectorXd default_unit_;
  RecommendationOptions options_;
  std::vector<Group> groups_;
  // Hash of a unit point's bytes → indices of the groups with that hash.
  std::unordered_map<std::size_t, std::vector<int>> group_index_;
  int seen_ = 0;
  int default_group_ = -1;
  int current_group_ = -1;
  Recommendation current_;
  std::optional<Challenger> challenger_;
  int repeated_trials_ = 0;
  std::vector<int> recommended_before_;
};

}  // namespace boptgmm
