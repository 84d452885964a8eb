#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <utility>

#include "boptgmm/domain/bits.h"
#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/optimizer/sobol.h"
#include "boptgmm/domain/optimizer/strategy.h"

namespace boptgmm {
namespace {

// Whether `unit` was evaluated already or is waiting to be.
bool AlreadyProposed(const ProposalContext& context, const Eigen::VectorXd& unit) {
  const Eigen::MatrixXd& points = context.history.unit_points();
  for (Eigen::Index r = 0; r < points.rows(); ++r) {
    if (BitEqual(points.row(r).transpose(), unit)) return true;
  }
  for (const Eigen::VectorXd& p : context.pending) {
    if (BitEqual(p, unit)) return true;
  }
  return false;
}

Eigen::VectorXd UniformPoint(int dims, RandomEngine& rng) {
  Eigen::VectorXd unit(dims);
  for (int i = 0; i < dims; ++i) unit[i] = UniformUnit(rng);
  return unit;
}

// Indices 0..n-1 ordered by key (ascending when `ascending`), ties by index.
std::vector<int> OrderBy(const Eigen::VectorXd& key, bool ascending) {
  std::vector<int> order(static_cast<std::size_t>(key.size()));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return ascending ? key[a] < key[b] : key[a] > key[b];
  });
  return order;
}

class SmacStrategy final : public Strategy {
 public:
  explicit SmacStrategy(SmacStrategyOptions options)
      : options_(std::move(options)),
        maximizer_(options_.maximizer),
        region_maximizer_(RegionMaximizerOptions(options_.maximizer)) {}

  std::string name() const override {
    return options_.trust_region.share > 0.0 ? "smac+tr" : "smac";
  }

  StrategyProposal Propose(const ProposalContext& context) const override {
    const int dims = context.space.dimension();
    const int design_size = InitialDesignSize(options_.initial_design, dims, context.budget);
    if (context.strategy_index < design_size) {
      // The design depends only on the run seed and its size, so every
      // proposal regenerates the same Sobol matrix.
      RandomEngine design_rng(context.run_seed);
      const Eigen::MatrixXd design = ScrambledSobol(dims, design_size, design_rng);
      return {design.row(context.strategy_index).transpose(), ProposalOrigin::kInitialDesign};
    }
    RandomEngine& rng = context.rng;
    if (context.history.empty() || UniformUnit(rng) < options_.random_probability) {
      return {UniformPoint(dims, rng), ProposalOrigin::kRandomInterleaved};
    }
    if (options_.trust_region.share > 0.0 && UniformUnit(rng) < options_.trust_region.share) {
      if (options_.trust_region.model == TrustRegionModel::kForest) {
        const Surrogate& surrogate = context.surrogate();
        const ForestAcquisition surface(surrogate.forest, options_.acquisition, surrogate.eta);
        return ProposeInTrustRegion(context, surface, design_size);
      }
      // The GP needs the encoded costs only: no forest is fitted for this trial.
      const LocalGp gp = FitLocalGp(
          context, EncodeCostsLogScaled(context.history.ModelCosts(context.failure_cost)));
      const GpAcquisition gp_surface(gp, options_.acquisition);
      return ProposeInTrustRegion(context, gp_surface, design_size);
    }
    const Surrogate& surrogate = context.surrogate();
    const ForestAcquisition surface(surrogate.forest, options_.acquisition, surrogate.eta);

    // Local-search starts: the best evaluated points by acquisition score,
    // then by predicted cost (SMAC's "best previous configs").
    const Eigen::MatrixXd& evaluated = context.history.unit_points();
    Eigen::VectorXd evaluated_scores;
    surface.Score(evaluated, &evaluated_scores);
    std::vector<Eigen::VectorXd> starts;
    const std::vector<int> by_score = OrderBy(evaluated_scores, /*ascending=*/false);
    const std::vector<int> by_cost = OrderBy(surrogate.predicted_means, /*ascending=*/true);
    for (int k = 0; k < options_.starts_by_score && k < static_cast<int>(by_score.size()); ++k) {
      starts.push_back(evaluated.row(by_score[k]).transpose());
    }
    for (int k = 0; k < options_.starts_by_cost && k < static_cast<int>(by_cost.size()); ++k) {
      starts.push_back(evaluated.row(by_cost[k]).transpose());
    }
    const int max_returned = static_cast<int>(starts.size()) +
                             options_.maximizer.num_random_starts + 16;
    const std::vector<ScoredCandidate> candidates = maximizer_.Maximize(
        surface, starts, UnitRegion::Cube(dims), max_returned, rng);
    for (const ScoredCandidate& candidate : candidates) {
      if (!AlreadyProposed(context, candidate.unit)) {
        return {candidate.unit, ProposalOrigin::kAcquisition};
      }
    }
    return {UniformPoint(dims, rng), ProposalOrigin::kRandomInterleaved};
  }

 private:
  static AcquisitionMaximizerOptions RegionMaximizerOptions(AcquisitionMaximizerOptions options) {
    // Inside the trust region the strategy draws its own candidates; the
    // maximiser only runs the local searches.
    options.num_random_candidates = 0;
    options.num_random_starts = 0;
    return options;
  }

  // A GP on the trials nearest the trust region's centre, learning the
  // surrogate's encoded log costs (so failed trials count as the worst).
  LocalGp FitLocalGp(const ProposalContext& context, const Eigen::VectorXd& encoded_costs) const {
    const LocalGpOptions& options = options_.trust_region.gp;
    const Eigen::MatrixXd& points = context.history.unit_points();
    const int n = static_cast<int>(points.rows());
    const Eigen::VectorXd& centre = context.recommendation.unit;
    Eigen::VectorXd distance(n);
    for (int i = 0; i < n; ++i) distance[i] = (points.row(i).transpose() - centre).squaredNorm();
    std::vector<int> order = OrderBy(distance, /*ascending=*/true);
    const int k = std::min(n, options.max_points);
    Eigen::MatrixXd x(k, points.cols());
    Eigen::VectorXd y(k);
    for (int i = 0; i < k; ++i) {
      x.row(i) = points.row(order[i]);
      y[i] = encoded_costs[order[i]];
    }
    return LocalGp::Fit(x, y, options);
  }

  // Side length of the trust region after replaying the trials that followed
  // the initial design (TuRBO's success/failure counters). A trial counts
  // only if it fell inside the region of its time, i.e. within length/2 of
  // the point recommended when it was proposed.
  double TrustRegionLength(const ProposalContext& context, int first_model_trial) const {
    const TrustRegionOptions& tr = options_.trust_region;
    const TrialHistory& history = context.history;
    const int dims = context.space.dimension();
    const int failure_tolerance =
        tr.failure_tolerance > 0 ? tr.failure_tolerance : std::clamp(dims, 4, 10);
    double best = std::numeric_limits<double>::infinity();
    for (int i = 0; i < std::min(first_model_trial, history.size()); ++i) {
      if (!history[i].failed) best = std::min(best, history[i].cost);
    }
    double length = tr.initial_length;
    int successes = 0;
    int failures = 0;
    for (int i = std::max(first_model_trial, 0); i < history.size(); ++i) {
      const Trial& trial = history[i];
      const int centre_trial = context.recommended_before[static_cast<std::size_t>(i)];
      const Eigen::VectorXd& centre =
          centre_trial >= 0 ? history[centre_trial].unit : context.space.default_unit();
      const bool inside =
          ((trial.unit - centre).cwiseAbs().array() <= 0.5 * length + 1e-12).all();
      if (inside) {
        const bool success = !trial.failed &&
                             (std::isinf(best) ||
                              trial.cost < best - tr.improvement_threshold * std::abs(best));
        if (success) {
          ++successes;
          failures = 0;
        } else {
          ++failures;
          successes = 0;
        }
        if (successes == tr.success_tolerance) {
          length = std::min(2.0 * length, tr.max_length);
          successes = 0;
        }
        if (failures == failure_tolerance) {
          length *= 0.5;
          failures = 0;
        }
        if (length < tr.min_length) length = tr.initial_length;
      }
      if (!trial.failed) best = std::min(best, trial.cost);
    }
    return length;
  }

  StrategyProposal ProposeInTrustRegion(const ProposalContext& context,
                                        const AcquisitionSurface& surface,
                                        int design_size) const {
    const TrustRegionOptions& tr = options_.trust_region;
    const int dims = context.space.dimension();
    RandomEngine& rng = context.rng;
    // Trials before this index were the default point and the design.
    const std::int64_t offset = context.history.size() +
                                static_cast<std::int64_t>(context.pending.size()) -
                                context.strategy_index;
    const int first_model_trial = static_cast<int>(offset + design_size);
    const double length = TrustRegionLength(context, first_model_trial);
    const Eigen::VectorXd& centre = context.recommendation.unit;
    UnitRegion region{(centre.array() - 0.5 * length).max(0.0).matrix(),
                      (centre.array() + 0.5 * length).min(1.0).matrix()};

    // TuRBO's candidates: the centre with a random subset of coordinates
    // (about perturbed_dimensions of them) redrawn uniformly in the region,
    // so that in high dimensions a candidate stays near the centre.
    const double probability = std::min(1.0, tr.perturbed_dimensions / dims);
    Eigen::MatrixXd candidates(tr.num_candidates, dims);
    for (int c = 0; c < tr.num_candidates; ++c) {
      candidates.row(c) = centre.transpose();
      bool any = false;
      for (int i = 0; i < dims; ++i) {
        if (UniformUnit(rng) < probability) {
          candidates(c, i) = region.lower[i] + UniformUnit(rng) * (region.upper[i] - region.lower[i]);
          any = true;
        }
      }
      if (!any) {
        const int i = static_cast<int>(UniformIndex(rng, static_cast<std::uint64_t>(dims)));
        candidates(c, i) = region.lower[i] + UniformUnit(rng) * (region.upper[i] - region.lower[i]);
      }
    }
    Eigen::VectorXd scores;
    surface.Score(candidates, &scores);
    const std::vector<int> order = OrderBy(scores, /*ascending=*/false);

    std::vector<ScoredCandidate> ranked;
    if (tr.local_search_starts > 0) {
      std::vector<Eigen::VectorXd> starts;
      for (int k = 0; k < tr.local_search_starts; ++k) {
        starts.push_back(candidates.row(order[k]).transpose());
      }
      ranked = region_maximizer_.Maximize(surface, starts, region,
                                          static_cast<int>(starts.size()), rng);
    }
    // A local-search result wins only if it beats the best sampled candidate;
    // on a flat surface the (random) candidate is the better proposal.
    const double best_candidate = scores[order[0]];
    for (const ScoredCandidate& candidate : ranked) {
      if (candidate.score > best_candidate && !AlreadyProposed(context, candidate.unit)) {
        return {candidate.unit, ProposalOrigin::kTrustRegion};
      }
    }
    for (const int c : order) {
      Eigen::VectorXd unit = candidates.row(c).transpose();
      if (!AlreadyProposed(context, unit)) return {std::move(unit), ProposalOrigin::kTrustRegion};
    }
    return {UniformPoint(dims, rng), ProposalOrigin::kRandomInterleaved};
  }

  SmacStrategyOptions options_;
  AcquisitionMaximizer maximizer_;
  AcquisitionMaximizer region_maximizer_;
};

}  // namespace

std::shared_ptr<const Strategy> MakeSmacStrategy(SmacStrategyOptions options) {
  std::string error;
  if (!options.IsValid(&error)) throw InvalidArgument("SmacStrategyOptions: " + error);
  return std::make_shared<const SmacStrategy>(std::move(options));
}

}  // namespace boptgmm
