#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <boost/math/special_functions/beta.hpp>
#include <catch2/catch.hpp>

#include "boptgmm/domain/bits.h"
#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/optimizer/optimizer.h"

namespace boptgmm {
namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::VectorXd Vec(std::initializer_list<double> values) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (const double x : values) v[i++] = x;
  return v;
}

std::string ThrownMessage(const std::function<void()>& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "(nothing thrown)";
}

double Branin(const Eigen::VectorXd& x) {
  const double b = 5.1 / (4.0 * kPi * kPi);
  const double c = 5.0 / kPi;
  const double t = 1.0 / (8.0 * kPi);
  const double q = x[1] - b * x[0] * x[0] + c * x[0] - 6.0;
  return q * q + 10.0 * (1.0 - t) * std::cos(x[0]) + 10.0;
}

// A cost in [0, 1): what the default (failure-fraction) recommendation rule takes.
double BowlCost(const Eigen::VectorXd& x) {
  Eigen::VectorXd peak = Eigen::VectorXd::LinSpaced(x.size(), 0.2, 0.7);
  return 1.0 - std::exp(-(x - peak).squaredNorm());
}

SearchSpace UnitBox(int dims) {
  return SearchSpace::FromBounds(Eigen::VectorXd::Zero(dims), Eigen::VectorXd::Ones(dims));
}

struct Step {
  Proposal proposal;
  double cost;
  bool failed;
};

// Runs ask/tell for `trials` steps; trial `fail_at` is told as failed.
std::vector<Step> Run(Optimizer& opt, int trials, const std::function<double(const Eigen::VectorXd&)>& f,
                      int fail_at = -1) {
  std::vector<Step> steps;
  for (int t = 0; t < trials; ++t) {
    const Proposal p = opt.Ask();
    if (t == fail_at) {
      opt.TellFailed(p.id);
      steps.push_back({p, 0.0, true});
    } else {
      const double cost = f(p.x);
      opt.Tell(p.id, cost);
      steps.push_back({p, cost, false});
    }
  }
  return steps;
}

TEST_CASE("The initial design follows SMAC's size rule", "[domain][optimizer]") {
  const InitialDesignOptions smac;
  CHECK(InitialDesignSize(smac, 2, 100) == 20);   // 10·D
  CHECK(InitialDesignSize(smac, 6, 100) == 25);   // 25 % of the budget
  CHECK(InitialDesignSize(smac, 35, 62) == 15);   // ⌊15.5⌋
  CHECK(InitialDesignSize(smac, 50, 200) == 50);
  CHECK(InitialDesignSize(smac, 3, 2) == 1);      // never below one point
  InitialDesignOptions fixed;
  fixed.size = 4;
  CHECK(InitialDesignSize(fixed, 50, 200) == 4);
  CHECK_THROWS_AS(InitialDesignSize(smac, 0, 10), InvalidArgument);

  OptimizerOptions options;
  options.budget = 40;
  Optimizer opt(UnitBox(3), options, 1);
  CHECK(opt.initial_design_size() == 11);  // default point + min(30, 10)
  std::vector<ProposalOrigin> origins;
  for (int t = 0; t < 14; ++t) {
    const Proposal p = opt.Ask();
    origins.push_back(p.origin);
    if (t == 0) CHECK(BitEqual(p.x, Vec({0.5, 0.5, 0.5})));
    opt.Tell(p.id, BowlCost(p.x));
  }
  CHECK(origins[0] == ProposalOrigin::kDefaultPoint);
  for (int t = 1; t <= 10; ++t) CHECK(origins[t] == ProposalOrigin::kInitialDesign);
  for (int t = 11; t < 14; ++t) CHECK(origins[t] != ProposalOrigin::kInitialDesign);

  options.evaluate_default_point = false;
  Optimizer without_default(UnitBox(3), options, 1);
  CHECK(without_default.initial_design_size() == 10);
  CHECK(without_default.Ask().origin == ProposalOrigin::kInitialDesign);
}

TEST_CASE("Two optimisers with the same seed and history propose identical points",
          "[domain][optimizer]") {
  OptimizerOptions options;
  options.budget = 30;
  Optimizer a(UnitBox(4), options, 1234);
  Optimizer b(UnitBox(4), options, 1234);
  const std::vector<Step> sa = Run(a, 30, BowlCost);
  const std::vector<Step> sb = Run(b, 30, BowlCost);
  for (int t = 0; t < 30; ++t) {
    INFO("trial " << t);
    CHECK(BitEqual(sa[t].proposal.x, sb[t].proposal.x));
    CHECK(sa[t].proposal.origin == sb[t].proposal.origin);
  }
  CHECK(BitEqual(a.recommendation().x, b.recommendation().x));

  Optimizer other(UnitBox(4), options, 1235);
  const std::vector<Step> so = Run(other, 12, BowlCost);
  CHECK(BitEqual(so[0].proposal.x, sa[0].proposal.x));  // both the default point
  CHECK_FALSE(BitEqual(so[1].proposal.x, sa[1].proposal.x));
}

TEST_CASE("Replaying a stored history into a new optimiser equals continuing",
          "[domain][optimizer]") {
  for (const bool smac_rule : {false, true}) {
    OptimizerOptions options = smac_rule ? OptimizerOptions::Smac() : OptimizerOptions{};
    options.budget = 30;
    Optimizer original(UnitBox(3), options, 99);
    const std::vector<Step> steps = Run(original, 30, BowlCost, /*fail_at=*/14);

    for (const int resume_at : {0, 1, 6, 13, 15, 22, 29}) {
      INFO("smac rule " << smac_rule << ", resumed after " << resume_at << " trials");
      Optimizer resumed(UnitBox(3), options, 99);
      for (int t = 0; t < resume_at; ++t) {
        if (steps[t].failed) {
          resumed.AddFailedTrial(steps[t].proposal.x);
        } else {
          resumed.AddTrial(steps[t].proposal.x, steps[t].cost);
        }
      }
      for (int t = resume_at; t < 30; ++t) {
        const Proposal p = resumed.Ask();
        REQUIRE(p.id == steps[t].proposal.id);
        REQUIRE(BitEqual(p.x, steps[t].proposal.x));
        if (steps[t].failed) {
          resumed.TellFailed(p.id);
        } else {
          resumed.Tell(p.id, steps[t].cost);
        }
      }
      CHECK(BitEqual(resumed.recommendation().x, original.recommendation().x));
      CHECK(resumed.recommendation_changes() == original.recommendation_changes());
      Optimizer copy = original;  // a copy continues identically too
      CHECK(BitEqual(resumed.Ask().x, copy.Ask().x));
    }
  }
}

TEST_CASE("Rejected calls throw InvalidArgument and leave the state unchanged",
          "[domain][optimizer]") {
  OptimizerOptions options;
  options.budget = 20;
  Optimizer opt(UnitBox(2), options, 5);
  Optimizer twin(UnitBox(2), options, 5);
  Run(opt, 12, BowlCost);
  Run(twin, 12, BowlCost);
  const Proposal p = opt.Ask();
  const Proposal q = twin.Ask();
  const int before_trials = opt.history().size();

  CHECK_THAT(ThrownMessage([&] { opt.Tell(999, 0.5); }),
             Catch::Contains("proposal 999 is not pending"));
  CHECK_THAT(ThrownMessage([&] { opt.Tell(3, 0.5); }),  // told long ago
             Catch::Contains("proposal 3 is not pending"));
  CHECK_THAT(ThrownMessage([&] { opt.Tell(p.id, std::nan("")); }), Catch::Contains("not finite"));
  CHECK_THAT(ThrownMessage([&] { opt.Tell(p.id, std::numeric_limits<double>::infinity()); }),
             Catch::Contains("cost inf is not finite"));
  CHECK_THAT(ThrownMessage([&] { opt.Tell(p.id, 1.5); }),
             Catch::Contains("cost 1.5 is outside [0, 1]"));
  CHECK_THAT(ThrownMessage([&] { opt.AddTrial(Vec({0.5}), 0.5); }),
             Catch::Contains("1 entries"));
  CHECK_THAT(ThrownMessage([&] { opt.AddTrial(Vec({0.5, 1.5}), 0.5); }),
             Catch::Contains("search box"));
  CHECK_THROWS_AS(opt.AddTrial(Vec({0.5, 0.5}), -std::numeric_limits<double>::infinity()),
                  InvalidArgument);
  CHECK_THROWS_AS(opt.AddFailedTrial(Vec({0.5, std::nan("")})), InvalidArgument);
  CHECK_THROWS_AS(opt.TellFailed(-1), InvalidArgument);

  CHECK(opt.history().size() == before_trials);
  REQUIRE(opt.pending().size() == 1);
  CHECK(opt.pending()[0].id == p.id);
  CHECK(BitEqual(opt.recommendation().x, twin.recommendation().x));
  // The same valid call still does the same thing on both.
  opt.Tell(p.id, BowlCost(p.x));
  twin.Tell(q.id, BowlCost(q.x));
  CHECK(opt.Tell(opt.Ask().id, 0.25).trial == twin.Tell(twin.Ask().id, 0.25).trial);
  CHECK(BitEqual(opt.Ask().x, twin.Ask().x));
  CHECK_THROWS_AS(opt.Tell(p.id, 0.5), InvalidArgument);  // told twice

  OptimizerOptions bad;
  bad.budget = 0;
  bad.smac.random_probability = 1.5;
  CHECK_THAT(ThrownMessage([&] { Optimizer(UnitBox(2), bad, 1); }),
             Catch::Contains("budget 0 < 1") && Catch::Contains("random_probability 1.5"));
  CHECK_THROWS_AS(Optimizer(UnitBox(2), OptimizerOptions{}, 1, nullptr), InvalidArgument);
}

TEST_CASE("Pending proposals are distinct and can be told in any order", "[domain][optimizer]") {
  OptimizerOptions options = OptimizerOptions::Smac();
  options.budget = 10;
  Optimizer opt(UnitBox(2), options, 8);
  Run(opt, 8, BowlCost);
  const Proposal a = opt.Ask();
  const Proposal b = opt.Ask();
  CHECK(a.id != b.id);
  CHECK_FALSE(BitEqual(a.x, b.x));
  opt.Tell(b.id, 0.4);
  opt.Tell(a.id, 0.6);
  CHECK(opt.history().size() == 10);
  CHECK(BitEqual(opt.history()[8].x, b.x));
  CHECK(opt.pending().empty());
}

TEST_CASE("Failed trials cost the worst observed cost and are never recommended",
          "[domain][optimizer]") {
  OptimizerOptions options = OptimizerOptions::Smac();
  Optimizer opt(UnitBox(2), options, 3);
  opt.AddTrial(Vec({0.1, 0.1}), 0.8);
  opt.AddFailedTrial(Vec({0.9, 0.9}));
  opt.AddTrial(Vec({0.2, 0.3}), 0.4);
  const TrialHistory& history = opt.history();
  CHECK(history[1].failed);
  CHECK(std::isnan(history[1].cost));
  const Eigen::VectorXd model = history.ModelCosts(std::nullopt);
  CHECK(model[1] == 0.8);
  CHECK(history.ModelCosts(2.0)[1] == 2.0);
  CHECK(opt.recommendation().trial == 2);
  // A failed point stays unrecommendable even if later told a low cost.
  opt.AddTrial(Vec({0.9, 0.9}), 0.0);
  CHECK(opt.recommendation().trial == 2);
}

TEST_CASE("SMAC's incumbent rule: strictly better replaces, ties keep the older",
          "[domain][optimizer]") {
  Optimizer opt(UnitBox(2), OptimizerOptions::Smac(), 1);
  CHECK(opt.recommendation().trial == -1);
  CHECK(BitEqual(opt.recommendation().x, Vec({0.5, 0.5})));

  struct Expect {
    Eigen::VectorXd x;
    double cost;
    int recommended;
    bool changed;
  };
  const std::vector<Expect> script{
      {Vec({0.5, 0.5}), 0.5, 0, false},  // the default point: same point, no event
      {Vec({0.1, 0.2}), 0.3, 1, true},
      {Vec({0.3, 0.2}), 0.3, 1, false},  // tie: the older stays
      {Vec({0.4, 0.9}), 0.2, 3, true},
      {Vec({0.6, 0.1}), 0.2, 3, false},
      {Vec({0.7, 0.7}), 0.25, 3, false},
      {Vec({0.4, 0.9}), 0.6, 4, true},   // trial 3's point re-evaluated: mean 0.4
  };
  int changes = 0;
  for (std::size_t i = 0; i < script.size(); ++i) {
    INFO("trial " << i);
    const TellResult r = opt.AddTrial(script[i].x, script[i].cost);
    CHECK(r.trial == static_cast<int>(i));
    CHECK(r.recommendation.trial == script[i].recommended);
    CHECK(r.recommendation_changed == script[i].changed);
    changes += script[i].changed ? 1 : 0;
  }
  CHECK(opt.recommendation_changes() == changes);
  CHECK(opt.recommendation().score == 0.2);
  CHECK(opt.recommendation().evaluations == 1);
}

TEST_CASE("The noise-robust rule does not jump to a single lucky point", "[domain][optimizer]") {
  // Costs are failure fractions of 8 episodes. The default point saw 2/8
  // successes; 40 other points were unremarkable; then one lucky 6/8.
  Optimizer robust(UnitBox(3), OptimizerOptions{}, 1);
  Optimizer smac(UnitBox(3), OptimizerOptions::Smac(), 1);
  auto tell_both = [&](const Eigen::VectorXd& x, int successes) {
    const double cost = 1.0 - successes / 8.0;
    robust.AddTrial(x, cost);
    smac.AddTrial(x, cost);
  };
  tell_both(Vec({0.5, 0.5, 0.5}), 2);
  RandomEngine rng(17);
  for (int i = 0; i < 40; ++i) {
    tell_both(Vec({UniformUnit(rng), UniformUnit(rng), UniformUnit(rng)}),
              static_cast<int>(UniformIndex(rng, 4)));  // 0..3 of 8
  }
  tell_both(Vec({0.9, 0.1, 0.3}), 6);
  CHECK(smac.recommendation().trial == 41);   // SMAC takes the lucky draw
  CHECK(robust.recommendation().trial == 0);  // the default point stays
  CHECK(robust.recommendation().score == Approx(0.3));  // (2 + 1) / (8 + 2)
  CHECK(robust.recommendation_changes() == 0);

  // Real evidence moves it: the same point told twice more (9/16, then
  // 14/24 successes). It wins once the lower 95 % bound of its success rate
  // under the Beta(0.3·16, 0.7·16) prior exceeds the default's 0.3.
  tell_both(Vec({0.9, 0.1, 0.3}), 3);
  const double bound_after_two = boost::math::ibeta_inv(4.8 + 9.0, 11.2 + 7.0, 0.05);
  CHECK(bound_after_two == Approx(0.2917).margin(1e-4));
  CHECK(robust.recommendation().trial == 0);
  const TellResult moved = robust.AddTrial(Vec({0.9, 0.1, 0.3}), 1.0 - 5.0 / 8.0);
  const double bound_after_three = boost::math::ibeta_inv(4.8 + 14.0, 11.2 + 10.0, 0.05);
  CHECK(bound_after_three == Approx(0.3425).margin(1e-4));
  CHECK(moved.recommendation_changed);
  CHECK(moved.recommendation.trial == 41);
  CHECK(moved.recommendation.evaluations == 3);
  CHECK(moved.recommendation.mean_cost == Approx(10.0 / 24.0));
  CHECK(moved.recommendation.score == Approx(bound_after_three).epsilon(1e-12));
  CHECK(robust.recommendation_changes() == 1);
}

TEST_CASE("The predicted-cost rule recommends the evaluated point the forest likes best",
          "[domain][optimizer]") {
  OptimizerOptions options = OptimizerOptions::Smac();
  options.recommendation.rule = RecommendationRule::kLowestPredictedCost;
  options.budget = 30;
  Optimizer opt(UnitBox(2), options, 21);
  Run(opt, 25, BowlCost);
  const Surrogate& surrogate = opt.surrogate();
  const Recommendation& r = opt.recommendation();
  REQUIRE(r.trial >= 0);
  CHECK(r.score == surrogate.predicted_means.minCoeff());
  CHECK(r.score == surrogate.predicted_means[r.trial]);
}

TEST_CASE("A challenger of the recommendation is evaluated again, the reference first",
          "[domain][optimizer]") {
  OptimizerOptions options;  // the robust rule, re-evaluation share 0.25
  options.budget = 10;       // initial design: default point + 2 Sobol points
  Optimizer opt(UnitBox(2), options, 4);
  REQUIRE(opt.initial_design_size() == 3);
  opt.AddTrial(Vec({0.5, 0.5}), 0.75);  // the default point: 2/8
  RandomEngine rng(2);
  for (int i = 0; i < 11; ++i) {
    opt.AddTrial(Vec({UniformUnit(rng), UniformUnit(rng)}), i % 2 == 0 ? 0.875 : 0.75);
  }
  const Eigen::VectorXd lucky = Vec({0.8, 0.2});
  opt.AddTrial(lucky, 0.25);  // 6/8: promising, not proven
  REQUIRE(opt.recommendation().trial == 0);
  REQUIRE(opt.history().size() == 13);

  // The reference has no more trials than the challenger: it goes first.
  const Proposal first = opt.Ask();
  CHECK(first.origin == ProposalOrigin::kReevaluation);
  CHECK(BitEqual(first.x, Vec({0.5, 0.5})));
  opt.Tell(first.id, 0.75);
  const Proposal second = opt.Ask();
  CHECK(second.origin == ProposalOrigin::kReevaluation);
  CHECK(BitEqual(second.x, lucky));
  // 11/16 successes against the default point's 4/16 is evidence: the
  // lower bound (prior mean 5/18, 16 episodes) is above 5/18.
  const TellResult told = opt.Tell(second.id, 0.375);  // 5/8
  CHECK(told.recommendation_changed);
  CHECK(told.recommendation.trial == 12);
  CHECK(told.recommendation.evaluations == 2);
  CHECK(told.recommendation.score ==
        Approx(boost::math::ibeta_inv(16.0 * 5.0 / 18.0 + 11.0, 16.0 * 13.0 / 18.0 + 5.0, 0.05)));
  CHECK(told.recommendation.score > 5.0 / 18.0);

  // With re-evaluation off the same history gets a model-based proposal.
  options.reevaluation_share = 0.0;
  Optimizer plain(UnitBox(2), options, 4);
  for (const Trial& t : opt.history().trials()) plain.AddTrial(t.x, t.cost);
  CHECK(plain.Ask().origin != ProposalOrigin::kReevaluation);
}

TEST_CASE("With a full trust-region share every model proposal comes from the region",
          "[domain][optimizer]") {
  OptimizerOptions options = OptimizerOptions::Smac();
  options.smac.random_probability = 0.0;
  options.smac.trust_region.share = 1.0;
  options.budget = 20;
  Optimizer opt(UnitBox(3), options, 12);
  const std::vector<Step> steps = Run(opt, 20, BowlCost);
  for (int t = opt.initial_design_size(); t < 20; ++t) {
    INFO("trial " << t);
    CHECK(steps[t].proposal.origin == ProposalOrigin::kTrustRegion);
    // The region has side ≤ max_length (1.6) around the recommendation, and
    // TuRBO's initial 0.8 until three successes in a row.
  }
  CHECK(opt.history().best_cost() < 0.05);  // the bowl's minimum is 0
}

// A strategy that walks along the diagonal: shows the seam works.
class DiagonalStrategy final : public Strategy {
 public:
  std::string name() const override { return "diagonal"; }
  StrategyProposal Propose(const ProposalContext& context) const override {
    const double t = 0.1 * static_cast<double>(context.strategy_index % 10);
    return {Eigen::VectorXd::Constant(context.space.dimension(), t), ProposalOrigin::kRandom};
  }
};

TEST_CASE("A custom strategy plugs into the optimiser", "[domain][optimizer]") {
  const SearchSpace space =
      SearchSpace::FromBounds(Vec({-1.0, 0.0}), Vec({1.0, 10.0}));
  Optimizer opt(space, OptimizerOptions::Smac(), 1, std::make_shared<DiagonalStrategy>());
  CHECK(opt.strategy().name() == "diagonal");
  CHECK(opt.Ask().origin == ProposalOrigin::kDefaultPoint);
  opt.Tell(0, 1.0);
  const Proposal p = opt.Ask();
  CHECK(p.x[0] == -1.0);
  CHECK(p.x[1] == 0.0);
  opt.Tell(p.id, 0.5);
  const Proposal q = opt.Ask();
  CHECK(q.x[0] == Approx(-0.8));
  CHECK(q.x[1] == Approx(1.0));
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double BestBranin(StrategyKind kind, std::uint64_t seed, int budget) {
  const SearchSpace space = SearchSpace::FromBounds(Vec({-5.0, 0.0}), Vec({10.0, 15.0}));
  OptimizerOptions options = OptimizerOptions::Smac();
  options.strategy = kind;
  options.budget = budget;
  Optimizer opt(space, options, seed);
  double best = std::numeric_limits<double>::infinity();
  for (int t = 0; t < budget; ++t) {
    const Proposal p = opt.Ask();
    const double value = Branin(p.x);
    best = std::min(best, value);
    opt.Tell(p.id, value);
  }
  return best;
}

TEST_CASE("On Branin with 60 trials SMAC's strategy beats random search", "[domain][optimizer]") {
  std::vector<double> smac;
  std::vector<double> random;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    smac.push_back(BestBranin(StrategyKind::kSmac, seed, 60));
    random.push_back(BestBranin(StrategyKind::kRandom, seed, 60));
  }
  const double smac_median = Median(smac);
  const double random_median = Median(random);
  INFO("smac median " << smac_median << ", random median " << random_median);
  // Observed (deterministic for these seeds): SMAC 0.4011, random 2.317;
  // f* = 0.397887. The margins leave room for last-bit differences only in
  // how far each run got, not for a change of behaviour.
  CHECK(smac_median < 0.42);
  CHECK(random_median > 2.0);
  CHECK(smac_median < 0.25 * random_median);
}

}  // namespace
}  // namespace boptgmm
