#pragma once
/// @file
/// The ask/tell Bayesian optimiser.
///
/// Its whole state is a pure function of (options, seed, the told trials in
/// order): proposal n draws its randomness from DeriveSeed of the seed and n,
/// the surrogate after t trials from DeriveSeed of the seed and t. So a new
/// optimiser told a stored history (AddTrial) continues exactly as the
/// original would have, bit for bit. Single-threaded by design.
///
/// Typical loop:
///   Optimizer opt(SearchSpace::FromUpdateSpace(space), options, seed);
///   Proposal p = opt.Ask();
///   TellResult r = opt.Tell(p.id, cost);      // or TellFailed(p.id)
///   if (r.recommendation_changed) DeepEvaluate(r.recommendation.x);

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "boptgmm/domain/optimizer/random_forest.h"
#include "boptgmm/domain/optimizer/recommendation.h"
#include "boptgmm/domain/optimizer/search_space.h"
#include "boptgmm/domain/optimizer/strategy.h"
#include "boptgmm/domain/optimizer/trial_history.h"

namespace boptgmm {

/// Which built-in strategy proposes points.
enum class StrategyKind {
  /// Random-forest BO as SMAC3's HPO facade, plus the trust-region share of
  /// OptimizerOptions::smac.trust_region (0 = exactly SMAC's algorithm).
  kSmac,
  /// Uniform random search (a baseline).
  kRandom,
};

/// Settings of an optimisation run. Defaults: SMAC3's HPO facade, with half
/// of the model-based proposals from a trust region and the noise-robust
/// recommendation rule (see docs/optimizer.md).
struct OptimizerOptions {
  /// Trials the run expects; sets the initial design's size (SMAC's n_trials).
  /// Asking beyond it is allowed.
  int budget = 100;
  StrategyKind strategy = StrategyKind::kSmac;
  /// Propose the search space's default point first (SMAC's default config).
  bool evaluate_default_point = true;
  SmacStrategyOptions smac;
  /// The surrogate (SMAC's forest settings by default).
  RandomForestOptions forest;
  RecommendationOptions recommendation;
  /// The cost the surrogate learns for a failed trial; unset = the worst
  /// valid cost observed so far.
  std::optional<double> failure_cost;
  /// After the initial design, evaluate the recommender's challenger again,
  /// and the recommendation whenever it has no more trials than the
  /// challenger (SMAC's intensification; only the kSuccessLowerBound rule
  /// names challengers), as long as re-evaluations stay within this share of
  /// all trials. 0 disables it.
  double reevaluation_share = 0.25;

  /// Exactly SMAC3's HPO facade: no trust region, SMAC's incumbent rule.
  static OptimizerOptions Smac();

  bool IsValid(std::string* error) const;
};

/// A point to evaluate.
struct Proposal {
  /// Identifies the proposal in Tell; the proposal number of the run.
  std::int64_t id = 0;
  /// The point in box units: evaluate exactly this.
  Eigen::VectorXd x;
  /// The same point in the unit cube.
  Eigen::VectorXd unit;
  ProposalOrigin origin = ProposalOrigin::kRandom;
};

/// What a Tell changed.
struct TellResult {
  /// Index of the new trial in history().
  int trial = 0;
  /// The recommended point moved (an event: deep-evaluate it).
  bool recommendation_changed = false;
  Recommendation recommendation;
};

/// Ask/tell BO over a SearchSpace. Copyable (strategies are immutable and
/// shared); a copy continues independently and identically.
class Optimizer {
 public:
  /// The built-in strategy of `options`.
  /// @throws InvalidArgument for invalid options.
  Optimizer(SearchSpace space, OptimizerOptions options, std::uint64_t seed);
  /// A custom strategy (the Strategy seam); `strategy` must not be null.
  /// @throws InvalidArgument for invalid options or a null strategy.
  Optimizer(SearchSpace space, OptimizerOptions options, std::uint64_t seed,
            std::shared_ptr<const Strategy> strategy);

  /// The next point to evaluate; it stays pending until told.
  Proposal Ask();

  /// Records the cost of a pending proposal and refits on the next use.
  /// @throws InvalidArgument (state unchanged) for an id that is not pending
  ///         (never asked, or already told) or a non-finite cost, or a cost the
  ///         recommendation rule cannot take.
  TellResult Tell(std::int64_t proposal_id, double cost);
  /// Records that a pending proposal could not be evaluated (e.g. the
  /// operator rejected the update); the surrogate sees it as the worst cost
  /// and it is never recommended. @throws InvalidArgument as Tell.
  TellResult TellFailed(std::int64_t proposal_id);

  /// Records a trial that this instance did not propose, e.g. when replaying
  /// a stored history into a new optimiser (which then continues exactly as
  /// the original). @throws InvalidArgument (state unchanged) for a point of
  /// the wrong size, non-finite or outside the box, or a cost as in Tell.
  TellResult AddTrial(const Eigen::VectorXd& x, double cost);
  /// A failed trial at x (see TellFailed). @throws InvalidArgument as AddTrial.
  TellResult AddFailedTrial(const Eigen::VectorXd& x);

  /// The current recommendation (the default point before any valid trial).
  const Recommendation& recommendation() const { return recommender_.current(); }
  /// How often the recommended point has moved so far.
  int recommendation_changes() const { return recommendation_changes_; }

  const TrialHistory& history() const { return history_; }
  /// Proposals asked and not told, in the order asked.
  const std::vector<Proposal>& pending() const { return pending_; }
  const SearchSpace& space() const { return space_; }
  const OptimizerOptions& options() const { return options_; }
  std::uint64_t seed() const { return seed_; }
  const Strategy& strategy() const { return *strategy_; }
  /// Trials of the initial design, the default point included.
  int initial_design_size() const;

  /// The surrogate fitted to the current history (fitted on first use).
  /// @throws InvalidArgument if nothing has been told.
  const Surrogate& surrogate();

 private:
  void CheckCost(double cost) const;
  TellResult Record(Trial trial);
  std::int64_t PendingIndex(std::int64_t proposal_id) const;
  // The point to evaluate again as proposal `number` (a challenger of the
  // recommendation, or the recommendation itself), if any.
  std::optional<Eigen::VectorXd> PointToReevaluate(std::int64_t number) const;

  SearchSpace space_;
  OptimizerOptions options_;
  std::uint64_t seed_;
  std::shared_ptr<const Strategy> strategy_;
  TrialHistory history_;
  std::vector<Proposal> pending_;
  Recommender recommender_;
  int recommendation_changes_ = 0;
  // The surrogate of the first surrogate_trials_ trials (the cache is a
  // function of the history, so it does not change results).
  std::optional<Surrogate> surrogate_;
  int surrogate_trials_ = -1;
};

}  // namespace boptgmm
