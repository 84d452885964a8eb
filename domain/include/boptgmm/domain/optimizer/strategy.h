#pragma once
/// @file
/// The seam between the ask/tell Optimizer and the ways of proposing points.
///
/// A Strategy turns the state of a run (the told trials, the pending
/// proposals, the recommendation) into the next unit-cube point. It keeps no
/// state of its own and draws randomness only from the engine it is handed,
/// which the optimiser seeds from (seed, proposal number): that is what makes
/// a run a pure function of its configuration, seed and history.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "boptgmm/domain/optimizer/acquisition.h"
#include "boptgmm/domain/optimizer/acquisition_maximizer.h"
#include "boptgmm/domain/optimizer/local_gp.h"
#include "boptgmm/domain/optimizer/recommendation.h"
#include "boptgmm/domain/optimizer/search_space.h"
#include "boptgmm/domain/optimizer/trial_history.h"
#include "boptgmm/domain/random.h"

namespace boptgmm {

/// Why a point was proposed.
enum class ProposalOrigin {
  kDefaultPoint,       ///< the search space's default point (evaluated first)
  kInitialDesign,      ///< a scrambled Sobol point of the initial design
  kAcquisition,        ///< maximiser of the acquisition over the whole cube
  kTrustRegion,        ///< maximiser of the acquisition inside the trust region
  kRandomInterleaved,  ///< SMAC's random interleaving: uniform in the cube
  kRandom,             ///< random search
  kReevaluation,       ///< a challenger of the recommendation evaluated again
};

/// A readable name ("default", "design", "acquisition", "trust-region",
/// "interleaved", "random", "reevaluation").
const char* ToString(ProposalOrigin origin);

/// What a strategy may look at when it proposes. Valid during one Propose call.
struct ProposalContext {
  const SearchSpace& space;
  /// The told trials, in the order they were told.
  const TrialHistory& history;
  /// Unit points asked but not told yet (a strategy should not repeat them).
  const std::vector<Eigen::VectorXd>& pending;
  const Recommendation& recommendation;
  /// For every told trial, the trial recommended when it was proposed (−1:
  /// the default point): Recommender::recommended_before().
  const std::vector<int>& recommended_before;
  /// Index of this proposal among the strategy's own (the default point, when
  /// the optimiser evaluates it, is not counted): told + pending trials − 1 if
  /// the default point is evaluated, else told + pending.
  std::int64_t strategy_index;
  /// The run's trial budget (for the initial-design rule).
  int budget;
  /// A seed for draws that belong to the run rather than the proposal (the
  /// initial design).
  std::uint64_t run_seed;
  /// The surrogate of the whole history, fitted on first use; the history
  /// must not be empty.
  std::function<const Surrogate&()> surrogate;
  /// The cost a failed trial counts as (OptimizerOptions::failure_cost), for
  /// strategies that model the costs without the forest.
  const std::optional<double>& failure_cost;
  /// This proposal's random stream.
  RandomEngine& rng;
};

/// A strategy's answer: a point in the unit cube and why.
struct StrategyProposal {
  Eigen::VectorXd unit;
  ProposalOrigin origin = ProposalOrigin::kRandom;
};

/// A way of proposing points. Implementations are immutable and must derive
/// every proposal from the context alone.
class Strategy {
 public:
  virtual ~Strategy() = default;
  /// A short name for logs and benchmarks.
  virtual std::string name() const = 0;
  /// The next point to evaluate.
  virtual StrategyProposal Propose(const ProposalContext& context) const = 0;
};

/// Size of the initial design (SMAC's SobolInitialDesign).
struct InitialDesignOptions {
  /// Number of Sobol points; −1 applies SMAC's rule
  /// max(1, min(per_dimension·D, ⌊max_ratio·budget⌋)).
  int size = -1;
  int per_dimension = 10;
  double max_ratio = 0.25;

  bool IsValid(std::string* error) const;
};

/// The number of Sobol points of the initial design for D dimensions and a
/// budget of trials (the default point, if evaluated, comes on top).
/// @throws InvalidArgument for invalid options, dims < 1 or budget < 1.
int InitialDesignSize(const InitialDesignOptions& options, int dims, int budget);

/// What scores candidates inside the trust region.
enum class TrustRegionModel {
  /// A LocalGp on the trials nearest the centre (interpolates; the default).
  kLocalGp,
  /// The global random forest (piecewise constant: near-random in a small box).
  kForest,
};

/// A TuRBO-like trust region around the recommendation: a box of side
/// length·(unit cube) that doubles after `success_tolerance` consecutive
/// improvements of the best cost and halves after `failure_tolerance`
/// consecutive non-improvements (back to initial_length below min_length).
/// As in TuRBO only trials inside the region (around the recommendation of
/// their time) move the counters; the state is replayed from the history at
/// every proposal.
struct TrustRegionOptions {
  /// Share of the model-based proposals (after random interleaving) drawn
  /// from the trust region; 0 disables it (SMAC's algorithm).
  double share = 0.5;
  double initial_length = 0.8;
  double min_length = 0.0078125;  // 0.5^7, TuRBO's
  double max_length = 1.6;
  int success_tolerance = 3;
  /// 0 = automatic: clamp(D, 4, 10) (TuRBO uses max(4, D), too slow for
  /// budgets of a few hundred trials in 50 dimensions).
  int failure_tolerance = 0;
  /// A relative improvement below this is not a success.
  double improvement_threshold = 1e-3;
  /// Candidates per proposal; each changes a random subset of coordinates.
  int num_candidates = 1000;
  /// Expected number of coordinates a candidate changes (TuRBO: 20).
  double perturbed_dimensions = 20.0;
  /// The best candidates that start a local search inside the region.
  int local_search_starts = 2;
  TrustRegionModel model = TrustRegionModel::kLocalGp;
  LocalGpOptions gp;

  bool IsValid(std::string* error) const;
};

/// The random-forest BO strategy: SMAC3's HPO facade, plus a share of
/// trust-region proposals (set trust_region.share = 0 for SMAC alone).
struct SmacStrategyOptions {
  InitialDesignOptions initial_design;
  AcquisitionKind acquisition = AcquisitionKind::kExpectedImprovementLog;
  AcquisitionMaximizerOptions maximizer;
  /// Local-search starts: the best evaluated points by acquisition score and
  /// by predicted cost (SMAC: 10 each).
  int starts_by_score = 10;
  int starts_by_cost = 10;
  /// Probability that a model-based proposal is uniformly random (SMAC: 0.2).
  double random_probability = 0.2;
  TrustRegionOptions trust_region;

  bool IsValid(std::string* error) const;
};

/// SMAC's algorithm: initial design, then acquisition maximisation with
/// random interleaving (and trust-region proposals if enabled).
/// @throws InvalidArgument for invalid options.
std::shared_ptr<const Strategy> MakeSmacStrategy(SmacStrategyOptions options);

/// Uniform random search over the cube.
std::shared_ptr<const Strategy> MakeRandomStrategy();

}  // namespace boptgmm
