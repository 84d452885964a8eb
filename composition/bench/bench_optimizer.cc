// `bopt-gmm-bench optimizer`: runs an optimisation strategy on standard test
// functions or the noisy binary task and prints one CSV row per evaluation
// plus one row with the final recommendation per seed. Figures go to
// docs/optimizer.md (scripts/bench_optimizer.sh runs the matrix).

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <iostream>
#include <limits>
#include <optional>
#include <string>

#include "bench_args.h"
#include "bench_commands.h"
#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/optimizer/optimizer.h"
#include "test_functions.h"

namespace boptgmm::bench {
namespace {

struct Args {
  std::string function;
  int dims = 0;
  int budget = 100;
  int seeds = 1;
  std::uint64_t first_seed = 1;
  std::string strategy = "smac";
  std::string recommend;  // empty: per function (see usage)
  double width = 0.35;
  double p0 = 0.3;
  int active = 0;
  int episodes = 8;
  bool evaluate_default = true;
  std::string acquisition = "ei";
  int candidates = -1;
  double tr_share = -1.0;
  int ls_cap = -1;
  double random_probability = -1.0;
  double tr_initial = -1.0;
  int tr_failures = -1;
  int tr_successes = -1;
  double tr_perturbed = -1.0;
  double reevaluation_share = -1.0;
  int starts_by_score = -1;
  int starts_by_cost = -1;
  int random_starts = -1;
  std::string tr_model;
  bool cpu_clock = false;
  bool header = true;
  bool quiet = false;
};

void PrintUsage(std::ostream& out) {
  out << "usage: bopt-gmm-bench optimizer --function NAME --dims D --budget N --seeds S\n"
         "           [--strategy smac|smac-exact|random] [--first-seed K]\n"
         "           [--recommend observed|predicted|robust] [--no-default]\n"
         "           [--acquisition ei|logei] [--candidates M] [--ls-cap N] [--random-prob X]\n"
         "           [--tr-share X] [--tr-initial L] [--tr-failures N] [--tr-successes N]\n"
         "           [--tr-perturbed N] [--tr-model gp|forest] [--reevaluate SHARE]\n"
         "           [--starts SCORE,COST,RANDOM] [--clock wall|cpu]\n"
         "           [--width W --p0 P --active A --episodes E] [--no-header] [--quiet]\n"
         "\n"
         "functions: branin (D=2), hartmann3 (D=3), hartmann6 (D=6), ackley, levy, rosenbrock,\n"
         "           noisy-binary (maximised success fraction; cost = 1 - fraction)\n"
         "strategies (named as in `bopt-gmm optimize --strategy` and stored runs):\n"
         "           smac = the optimiser's default (SMAC plus trust-region proposals);\n"
         "           smac-exact = SMAC3's HPO facade as is; random = random search.\n"
         "recommend: observed = lowest observed cost, SMAC's incumbent rule (default for\n"
         "           deterministic functions),\n"
         "           predicted = lowest forest-predicted cost, robust = Beta-binomial\n"
         "           lower bound (default for noisy-binary).\n"
         "reevaluate: share of trials that may re-evaluate a challenger of the recommendation\n"
         "           (robust rule only; default 0.25, 0 for --strategy random).\n"
         "Prints CSV: function,dims,strategy,seed,eval,value,best_so_far,ask_ms,tell_ms,x\n"
         "(+ true_p for noisy-binary); x joins the evaluated coordinates with ';'. After each\n"
         "seed a row with eval=recommended gives the final recommendation (ask_ms/tell_ms\n"
         "are then the run's totals). --quiet prints only the recommended rows.\n"
         "--clock cpu times ask/tell in process CPU time instead of wall time.\n";
}

bool ParseArgs(int argc, char** argv, Args* args) {
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw InvalidArgument("option " + flag + " needs a value");
      return argv[++i];
    };
    // A whole number in [minimum, maximum] (std::stoi would take "12abc").
    auto integer = [&](int minimum, int maximum) {
      const std::string text = value();
      int number = 0;
      if (!ParseInt(text.c_str(), minimum, maximum, &number)) {
        throw InvalidArgument(flag + " needs an integer in [" + std::to_string(minimum) + ", " +
                              std::to_string(maximum) + "], got '" + text + "'");
      }
      return number;
    };
    if (flag == "--help" || flag == "-h") {
      PrintUsage(std::cout);
      std::exit(0);
    } else if (flag == "--function") {
      args->function = value();
    } else if (flag == "--dims") {
      args->dims = integer(1, 1000);
    } else if (flag == "--budget") {
      args->budget = integer(1, 1000000);
    } else if (flag == "--seeds") {
      args->seeds = integer(1, 100000);
    } else if (flag == "--first-seed") {
      args->first_seed = std::stoull(value());
    } else if (flag == "--strategy") {
      args->strategy = value();
    } else if (flag == "--recommend") {
      args->recommend = value();
    } else if (flag == "--width") {
      args->width = std::stod(value());
    } else if (flag == "--p0") {
      args->p0 = std::stod(value());
    } else if (flag == "--active") {
      args->active = integer(0, 1000);
    } else if (flag == "--episodes") {
      args->episodes = integer(1, 10000);
    } else if (flag == "--no-default") {
      args->evaluate_default = false;
    } else if (flag == "--acquisition") {
      args->acquisition = value();
    } else if (flag == "--candidates") {
      args->candidates = integer(0, 10000000);
    } else if (flag == "--tr-share") {
      args->tr_share = std::stod(value());
    } else if (flag == "--ls-cap") {
      args->ls_cap = integer(0, 10000000);
    } else if (flag == "--random-prob") {
      args->random_probability = std::stod(value());
    } else if (flag == "--tr-initial") {
      args->tr_initial = std::stod(value());
    } else if (flag == "--tr-failures") {
      args->tr_failures = integer(0, 100000);
    } else if (flag == "--tr-successes") {
      args->tr_successes = integer(1, 100000);
    } else if (flag == "--tr-perturbed") {
      args->tr_perturbed = std::stod(value());
    } else if (flag == "--starts") {
      // score,cost,random: local-search starts by acquisition, by predicted
      // cost and from the best random candidates.
      const std::string list = value();
      if (std::sscanf(list.c_str(), "%d,%d,%d", &args->starts_by_score, &args->starts_by_cost,
                      &args->random_starts) != 3) {
        throw InvalidArgument("--starts needs SCORE,COST,RANDOM, got '" + list + "'");
      }
    } else if (flag == "--clock") {
      const std::string clock = value();
      if (clock != "wall" && clock != "cpu") {
        throw InvalidArgument("--clock is wall or cpu, not '" + clock + "'");
      }
      args->cpu_clock = clock == "cpu";
    } else if (flag == "--tr-model") {
      args->tr_model = value();
    } else if (flag == "--reevaluate") {
      args->reevaluation_share = std::stod(value());
    } else if (flag == "--no-header") {
      args->header = false;
    } else if (flag == "--quiet") {
      args->quiet = true;
    } else {
      std::cerr << "optimizer: unknown option '" << flag << "'\n";
      return false;
    }
  }
  if (args->function.empty()) {
    std::cerr << "optimizer: --function is required\n";
    return false;
  }
  return true;
}

OptimizerOptions MakeOptions(const Args& args, bool noisy) {
  OptimizerOptions options;
  if (args.strategy == "smac-exact") {
    options = OptimizerOptions::Smac();
  } else if (args.strategy == "random") {
    options.strategy = StrategyKind::kRandom;
  } else if (args.strategy == "hybrid") {
    // The bench's former name of the default, refused rather than guessed.
    throw InvalidArgument("strategy 'hybrid' is now called 'smac' (SMAC3 as is: 'smac-exact')");
  } else if (args.strategy != "smac") {
    throw InvalidArgument("unknown strategy '" + args.strategy + "' (smac, smac-exact, random)");
  }
  options.budget = args.budget;
  options.evaluate_default_point = args.evaluate_default;
  const std::string recommend = !args.recommend.empty() ? args.recommend
                                : noisy                 ? "robust"
                                                        : "observed";
  if (recommend == "observed") {
    options.recommendation.rule = RecommendationRule::kLowestObservedCost;
  } else if (recommend == "predicted") {
    options.recommendation.rule = RecommendationRule::kLowestPredictedCost;
  } else if (recommend == "robust") {
    options.recommendation.rule = RecommendationRule::kSuccessLowerBound;
    options.recommendation.cost_scale = 1.0;
    options.recommendation.episodes_per_trial = args.episodes;
  } else {
    throw InvalidArgument("unknown recommendation rule '" + recommend +
                          "' (observed, predicted, robust)");
  }
  if (args.acquisition == "logei") {
    options.smac.acquisition = AcquisitionKind::kLogExpectedImprovementLog;
  } else if (args.acquisition != "ei") {
    throw InvalidArgument("unknown acquisition '" + args.acquisition + "' (ei, logei)");
  }
  if (args.candidates >= 0) {
    options.smac.maximizer.num_random_candidates = args.candidates;
    options.smac.maximizer.num_random_starts =
        std::min(options.smac.maximizer.num_random_starts, args.candidates);
  }
  if (args.tr_share >= 0.0) options.smac.trust_region.share = args.tr_share;
  if (args.ls_cap >= 0) options.smac.maximizer.max_neighbour_evaluations = args.ls_cap;
  if (args.random_probability >= 0.0) options.smac.random_probability = args.random_probability;
  TrustRegionOptions& tr = options.smac.trust_region;
  if (args.tr_initial > 0.0) tr.initial_length = args.tr_initial;
  if (args.tr_failures >= 0) tr.failure_tolerance = args.tr_failures;
  if (args.tr_successes > 0) tr.success_tolerance = args.tr_successes;
  if (args.tr_perturbed > 0.0) tr.perturbed_dimensions = args.tr_perturbed;
  if (args.starts_by_score >= 0) options.smac.starts_by_score = args.starts_by_score;
  if (args.starts_by_cost >= 0) options.smac.starts_by_cost = args.starts_by_cost;
  if (args.random_starts >= 0) options.smac.maximizer.num_random_starts = args.random_starts;
  if (args.tr_model == "forest") {
    tr.model = TrustRegionModel::kForest;
  } else if (!args.tr_model.empty() && args.tr_model != "gp") {
    throw InvalidArgument("unknown trust-region model '" + args.tr_model + "' (gp, forest)");
  }
  // Random search stays pure random search unless asked otherwise.
  if (args.reevaluation_share >= 0.0) {
    options.reevaluation_share = args.reevaluation_share;
  } else if (args.strategy == "random") {
    options.reevaluation_share = 0.0;
  }
  return options;
}

std::string JoinPoint(const Eigen::VectorXd& x) {
  std::string out;
  char buffer[32];
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    std::snprintf(buffer, sizeof(buffer), "%.17g", x[i]);
    if (i > 0) out += ';';
    out += buffer;
  }
  return out;
}

// Milliseconds of wall time (steady clock) or of this process's CPU time;
// the optimiser is single-threaded, so CPU time is its time on one core even
// when other processes compete for the machine.
double NowMs(bool cpu_clock) {
  if (cpu_clock) return 1000.0 * static_cast<double>(std::clock()) / CLOCKS_PER_SEC;
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

int Run(const Args& args) {
  const bool noisy = args.function == "noisy-binary";
  std::optional<TestFunction> function;
  int dims = args.dims;
  if (!noisy) {
    function = MakeTestFunction(args.function, args.dims);
    dims = function->dims;
  } else if (dims < 1) {
    throw InvalidArgument("noisy-binary needs --dims D >= 1");
  }
  const OptimizerOptions options = MakeOptions(args, noisy);
  const SearchSpace space =
      noisy ? SearchSpace::FromBounds(Eigen::VectorXd::Zero(dims), Eigen::VectorXd::Ones(dims))
            : SearchSpace::FromBounds(function->lower, function->upper);

  if (args.header) {
    std::printf("function,dims,strategy,seed,eval,value,best_so_far,ask_ms,tell_ms,x%s\n",
                noisy ? ",true_p" : "");
  }
  for (int s = 0; s < args.seeds; ++s) {
    const std::uint64_t seed = args.first_seed + static_cast<std::uint64_t>(s);
    std::optional<NoisyBinaryTask> task;
    if (noisy) {
      task.emplace(dims, args.width, args.p0, args.active > 0 ? args.active : dims, args.episodes,
                   DeriveSeed(seed, 0x7a5c));
    }
    Optimizer optimizer(space, options, seed);
    // Maximised for the noisy task, minimised otherwise.
    double best = noisy ? -std::numeric_limits<double>::infinity()
                        : std::numeric_limits<double>::infinity();
    double total_ask = 0.0;
    double total_tell = 0.0;
    for (int e = 1; e <= args.budget; ++e) {
      const double t0 = NowMs(args.cpu_clock);
      const Proposal proposal = optimizer.Ask();
      const double t1 = NowMs(args.cpu_clock);
      double value = 0.0;
      double cost = 0.0;
      double true_p = 0.0;
      if (noisy) {
        // Common random numbers: evaluation e of a seed sees the same draws
        // under every strategy.
        RandomEngine noise(DeriveSeed(DeriveSeed(seed, 0xb0b), static_cast<std::uint64_t>(e)));
        value = task->Evaluate(proposal.unit, noise);
        true_p = task->SuccessProbability(proposal.unit);
        cost = 1.0 - value;
        best = std::max(best, value);
      } else {
        value = function->value(proposal.x);
        cost = value;
        best = std::min(best, value);
      }
      const double t2 = NowMs(args.cpu_clock);
      optimizer.Tell(proposal.id, cost);
      const double t3 = NowMs(args.cpu_clock);
      const double ask_ms = t1 - t0;
      const double tell_ms = t3 - t2;
      total_ask += ask_ms;
      total_tell += tell_ms;
      if (!args.quiet) {
        std::printf("%s,%d,%s,%llu,%d,%.10g,%.10g,%.4f,%.4f,%s", args.function.c_str(), dims,
                    args.strategy.c_str(), static_cast<unsigned long long>(seed), e, value, best,
                    ask_ms, tell_ms, JoinPoint(proposal.x).c_str());
        if (noisy) std::printf(",%.10g", true_p);
        std::printf("\n");
      }
    }
    const Recommendation& r = optimizer.recommendation();
    const double value = noisy ? 1.0 - r.mean_cost : function->value(r.x);
    std::printf("%s,%d,%s,%llu,recommended,%.10g,%.10g,%.3f,%.3f,%s", args.function.c_str(), dims,
                args.strategy.c_str(), static_cast<unsigned long long>(seed), value, best,
                total_ask, total_tell, JoinPoint(r.x).c_str());
    if (noisy) std::printf(",%.10g", task->SuccessProbability(r.unit));
    std::printf("\n");
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace

int RunOptimizer(int argc, char** argv) {
  Args args;
  try {
    if (!ParseArgs(argc, argv, &args)) {
      PrintUsage(std::cerr);
      return 2;
    }
    return Run(args);
  } catch (const std::exception& e) {
    std::cerr << "optimizer: " << e.what() << "\n";
    return 2;
  }
}

}  // namespace boptgmm::bench
