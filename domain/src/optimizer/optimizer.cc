#include "boptgmm/domain/optimizer/optimizer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/random.h"

namespace boptgmm {
namespace {

// Independent streams derived from the run's seed.
constexpr std::uint64_t kProposalStream = 1;
constexpr std::uint64_t kSurrogateStream = 2;
constexpr std::uint64_t kDesignStream = 3;

std::shared_ptr<const Strategy> BuiltInStrategy(const OptimizerOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw InvalidArgument("OptimizerOptions: " + error);
  switch (options.strategy) {
    case StrategyKind::kSmac: return MakeSmacStrategy(options.smac);
    case StrategyKind::kRandom: return MakeRandomStrategy();
  }
  throw InvalidArgument("OptimizerOptions: unknown strategy kind");
}

}  // namespace

OptimizerOptions OptimizerOptions::Smac() {
  OptimizerOptions options;
  options.smac.trust_region.share = 0.0;
  options.smac.maximizer.max_neighbour_evaluations = 0;
  options.recommendation.rule = RecommendationRule::kLowestObservedCost;
  return options;
}

bool OptimizerOptions::IsValid(std::string* error) const {
  std::ostringstream message;
  std::string part;
  if (budget < 1) message << "budget " << budget << " < 1; ";
  if (!smac.IsValid(&part)) message << "smac: " << part;
  if (!forest.IsValid(&part)) message << "forest: " << part << "; ";
  if (!recommendation.IsValid(&part)) message << "recommendation: " << part;
  if (!(reevaluation_share >= 0.0 && reevaluation_share <= 1.0)) {
    message << "reevaluation_share " << reevaluation_share << " is not in [0, 1]; ";
  }
  if (failure_cost.has_value() && !std::isfinite(*failure_cost)) {
    message << "failure_cost " << *failure_cost << " is not finite; ";
  }
  const std::string text = message.str();
  if (error != nullptr) *error = text;
  return text.empty();
}

Optimizer::Optimizer(SearchSpace space, OptimizerOptions options, std::uint64_t seed)
    : Optimizer(space, options, seed, BuiltInStrategy(options)) {}

Optimizer::Optimizer(SearchSpace space, OptimizerOptions options, std::uint64_t seed,
                     std::shared_ptr<const Strategy> strategy)
    : space_(std::move(space)),
      options_(std::move(options)),
      seed_(seed),
      strategy_(std::move(strategy)),
      history_(space_.dimension()),
      recommender_(space_, options_.recommendation) {
  std::string error;
  if (!options_.IsValid(&error)) throw InvalidArgument("OptimizerOptions: " + error);
  if (strategy_ == nullptr) throw InvalidArgument("Optimizer: the strategy is null");
}

int Optimizer::initial_design_size() const {
  const int default_point = options_.evaluate_default_point ? 1 : 0;
  if (options_.strategy != StrategyKind::kSmac) return default_point;
  return default_point +
         InitialDesignSize(options_.smac.initial_design, space_.dimension(), options_.budget);
}

const Surrogate& Optimizer::surrogate() {
  if (history_.empty()) throw InvalidArgument("Optimizer: no surrogate before the first trial");
  if (!surrogate_.has_value() || surrogate_trials_ != history_.size()) {
    const std::uint64_t seed =
        DeriveSeed(DeriveSeed(seed_, kSurrogateStream), static_cast<std::uint64_t>(history_.size()));
    surrogate_ = FitSurrogate(history_, options_.failure_cost, options_.forest, seed);
    surrogate_trials_ = history_.size();
  }
  return *surrogate_;
}

Proposal Optimizer::Ask() {
  const std::int64_t number = history_.size() + static_cast<std::int64_t>(pending_.size());
  Proposal proposal;
  proposal.id = number;
  if (options_.evaluate_default_point && number == 0) {
    proposal.x = space_.default_point();
    proposal.unit = space_.default_unit();
    proposal.origin = ProposalOrigin::kDefaultPoint;
  } else if (std::optional<Eigen::VectorXd> again = PointToReevaluate(number)) {
    proposal.x = std::move(*again);
    proposal.unit = space_.ToUnit(proposal.x);
    proposal.origin = ProposalOrigin::kReevaluation;
  } else {
    RandomEngine rng(DeriveSeed(DeriveSeed(seed_, kProposalStream), static_cast<std::uint64_t>(number)));
    std::vector<Eigen::VectorXd> pending_units;
    pending_units.reserve(pending_.size());
    for (const Proposal& p : pending_) pending_units.push_back(p.unit);
    const ProposalContext context{
        space_,
        history_,
        pending_units,
        recommender_.current(),
        recommender_.recommended_before(),
        number - (options_.evaluate_default_point ? 1 : 0),
        options_.budget,
        DeriveSeed(seed_, kDesignStream),
        [this]() -> const Surrogate& { return surrogate(); },
        options_.failure_cost,
        rng};
    StrategyProposal proposed = strategy_->Propose(context);
    if (proposed.unit.size() != space_.dimension() || !proposed.unit.allFinite()) {
      std::ostringstream message;
      message << "Optimizer: strategy '" << strategy_->name() << "' proposed a point with "
              << proposed.unit.size() << " entries (finite: " << proposed.unit.allFinite()
              << "), expected " << space_.dimension() << " finite entries";
      throw InvalidArgument(message.str());
    }
    // The unit point is re-derived from x, exactly as a replayed trial's is,
    // so that Tell and AddTrial store bit-identical model inputs.
    proposal.x = space_.FromUnit(proposed.unit.cwiseMax(0.0).cwiseMin(1.0));
    proposal.unit = space_.ToUnit(proposal.x);
    proposal.origin = proposed.origin;
  }
  pending_.push_back(proposal);
  return proposal;
}

std::optional<Eigen::VectorXd> Optimizer::PointToReevaluate(std::int64_t number) const {
  const std::optional<Challenger>& challenger = recommender_.challenger();
  if (options_.reevaluation_share <= 0.0 || !challenger.has_value()) return std::nullopt;
  if (number < initial_design_size()) return std::nullopt;
  // SMAC's intensification: the recommendation is evaluated as often as its
  // challenger before the challenger gets another trial, so that the
  // reference is not a single noisy draw either.
  const Recommendation& current = recommender_.current();
  const bool reference_first =
      current.trial >= 0 && current.evaluations <= challenger->evaluations &&
      current.evaluations < options_.recommendation.max_trials_per_point;
  const Eigen::VectorXd& target = reference_first ? current.x : challenger->x;
  int pending_repeats = 0;
  for (const Proposal& p : pending_) {
    if (p.origin != ProposalOrigin::kReevaluation) continue;
    ++pending_repeats;
    if (p.x == target) return std::nullopt;  // already on its way
  }
  const double allowed = options_.reevaluation_share * static_cast<double>(number + 1);
  if (recommender_.repeated_trials() + pending_repeats + 1 > allowed) return std::nullopt;
  return target;
}

std::int64_t Optimizer::PendingIndex(std::int64_t proposal_id) const {
  for (std::size_t i = 0; i < pending_.size(); ++i) {
    if (pending_[i].id == proposal_id) return static_cast<std::int64_t>(i);
  }
  std::ostringstream message;
  message << "Optimizer: proposal " << proposal_id
          << " is not pending (never asked, or already told); pending proposals: "
          << pending_.size();
  throw InvalidArgument(message.str());
}

void Optimizer::CheckCost(double cost) const {
  if (!std::isfinite(cost)) {
    std::ostringstream message;
    message << "Optimizer: cost " << cost
            << " is not finite (tell an unevaluable point with TellFailed)";
    throw InvalidArgument(message.str());
  }
  recommender_.CheckCost(cost);
}

TellResult Optimizer::Tell(std::int64_t proposal_id, double cost) {
  const std::int64_t index = PendingIndex(proposal_id);
  CheckCost(cost);
  const Proposal& proposal = pending_[static_cast<std::size_t>(index)];
  Trial trial{proposal.x, proposal.unit, cost, false};
  pending_.erase(pending_.begin() + index);
  return Record(std::move(trial));
}

TellResult Optimizer::TellFailed(std::int64_t proposal_id) {
  const std::int64_t index = PendingIndex(proposal_id);
  const Proposal& proposal = pending_[static_cast<std::size_t>(index)];
  Trial trial{proposal.x, proposal.unit, std::numeric_limits<double>::quiet_NaN(), true};
  pending_.erase(pending_.begin() + index);
  return Record(std::move(trial));
}

TellResult Optimizer::AddTrial(const Eigen::VectorXd& x, double cost) {
  if (!space_.Contains(x)) {
    std::ostringstream message;
    message << "Optimizer: trial point with " << x.size() << " entries is not a finite point of the "
            << space_.dimension() << "-dimensional search box";
    throw InvalidArgument(message.str());
  }
  CheckCost(cost);
  return Record(Trial{x, space_.ToUnit(x), cost, false});
}

TellResult Optimizer::AddFailedTrial(const Eigen::VectorXd& x) {
  if (!space_.Contains(x)) {
    std::ostringstream message;
    message << "Optimizer: failed trial point with " << x.size()
            << " entries is not a finite point of the " << space_.dimension()
            << "-dimensional search box";
    throw InvalidArgument(message.str());
  }
  return Record(Trial{x, space_.ToUnit(x), std::numeric_limits<double>::quiet_NaN(), true});
}

TellResult Optimizer::Record(Trial trial) {
  history_.Add(std::move(trial));
  // With validated input the forest cannot fail here, so the state stays
  // consistent; only the kLowestPredictedCost rule fits it on Tell.
  const Surrogate* fitted = nullptr;
  if (recommender_.needs_surrogate() && history_.num_valid() > 0) fitted = &surrogate();
  const bool changed = recommender_.Update(history_, fitted);
  if (changed) ++recommendation_changes_;
  return TellResult{history_.size() - 1, changed, recommender_.current()};
}

}  // namespace boptgmm
