// `bopt-gmm-bench calibrate`: the calibration of a simulated task
// (docs/tasks.md). Records demonstrations exactly as `bopt-gmm demos` does,
// fits the base GMM as `bopt-gmm fit` does, evaluates it on held-out episodes,
// then runs a short Bayesian-optimisation search per update space and
// re-evaluates the best points found on the same held-out episodes.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "bench_commands.h"
#include "boptgmm/adapters/mujoco/episode_csv.h"
#include "boptgmm/adapters/mujoco/mujoco_tasks.h"
#include "boptgmm/application/episodes.h"
#include "boptgmm/domain/demonstration.h"
#include "boptgmm/domain/em.h"
#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/optimizer/optimizer.h"
#include "boptgmm/domain/random.h"
#include "boptgmm/domain/update_space.h"
#include "boptgmm/infrastructure/thread_pool_executor.h"

namespace boptgmm::bench {
namespace {

struct Args {
  std::string task;
  std::uint64_t demo_seed = 1;
  int demos = 10;
  int components = 5;
  std::uint64_t fit_seed = 0;
  std::uint64_t eval_seed = 1000;
  int eval_episodes = 200;
  std::vector<std::string> operators;
  std::vector<std::string> blocks = {"state"};
  int trials = 60;
  int trial_episodes = 8;
  bool common_seeds = false;
  bool print_updates = false;
  std::uint64_t search_seed = 7;
  std::string strategy = "smac";
  int reevaluate = 3;
  int threads = 1;
  double noise = -1.0;   // < 0: the task's default demonstrator noise
  double jitter = -1.0;  // < 0: the task's default waypoint jitter
  std::string model;     // empty: the shipped model
  double threshold = -1.0;  // < 0: the task's success threshold
  std::vector<std::string> ranges;  // "start_x=0.3,0.4" overrides
};

void PrintUsage(std::ostream& out) {
  out << "usage: bopt-gmm-bench calibrate --task T [--demo-seed S] [--demos N] [--components K]\n"
         "           [--fit-seed S] [--eval-seed S] [--eval-episodes N]\n"
         "           [--operators OPS[,OPS...]] [--block state|cross|both]\n"
         "           [--trials N] [--trial-episodes E] [--search-seed S] [--common-seeds]\n"
         "           [--print-updates]\n"
         "           [--strategy smac|random|coordinate] [--reevaluate R] [--threads M]\n"
         "           [--noise V] [--jitter J] [--model FILE] [--threshold X]\n"
         "           [--range NAME=LOW,HIGH ...]\n"
         "\n"
         "Demonstrations: the first N successful scripted episodes of DeriveSeed(demo-seed, i)\n"
         "(as `bopt-gmm demos`); base GMM: EM with K components, defaults, RandomEngine(fit-seed)\n"
         "(as `bopt-gmm fit`); evaluation: EpisodeSeeds(eval-seed, eval-episodes). For each\n"
         "update space (operators x block, default bounds) the optimiser (default options,\n"
         "budget = trials) proposes updates, each scored on trial-episodes fresh episodes\n"
         "(EpisodeSeeds(DeriveSeed(search-seed, trial), E)); the recommendation and the\n"
         "R best observed points are then re-evaluated on the evaluation episodes.\n"
         "--common-seeds scores every trial on the same EpisodeSeeds(search-seed, E) (common\n"
         "random numbers: less noisy comparisons, at the risk of fitting those episodes).\n"
         "--strategy coordinate: first-improvement coordinate search from the identity (each\n"
         "coordinate to its bounds and half-way), meant for --common-seeds.\n"
         "--noise/--jitter override the demonstrator's velocity noise (m/s) and waypoint\n"
         "jitter (m); --model loads another MJCF file; --threshold changes the success\n"
         "threshold (m or rad) of the environment (not of the demonstrator); --range sets\n"
         "a randomisation range (object_x, object_y, start_x, start_y, start_z; world, m).\n";
}

std::vector<std::string> SplitCommas(const std::string& text) {
  std::vector<std::string> parts;
  std::stringstream in(text);
  std::string part;
  while (std::getline(in, part, ',')) {
    if (!part.empty()) parts.push_back(part);
  }
  return parts;
}

bool ParseArgs(int argc, char** argv, Args* args) {
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--common-seeds" || flag == "--print-updates") {
      (flag == "--common-seeds" ? args->common_seeds : args->print_updates) = true;
      continue;
    }
    if (i + 1 >= argc) return false;
    const std::string value = argv[++i];
    if (flag == "--task") {
      args->task = value;
    } else if (flag == "--demo-seed") {
      args->demo_seed = std::strtoull(value.c_str(), nullptr, 10);
    } else if (flag == "--demos") {
      args->demos = std::atoi(value.c_str());
    } else if (flag == "--components") {
      args->components = std::atoi(value.c_str());
    } else if (flag == "--fit-seed") {
      args->fit_seed = std::strtoull(value.c_str(), nullptr, 10);
    } else if (flag == "--eval-seed") {
      args->eval_seed = std::strtoull(value.c_str(), nullptr, 10);
    } else if (flag == "--eval-episodes") {
      args->eval_episodes = std::atoi(value.c_str());
    } else if (flag == "--operators") {
      args->operators = SplitCommas(value);
    } else if (flag == "--block") {
      if (value == "both") {
        args->blocks = {"state", "cross"};
      } else if (value == "state" || value == "cross") {
        args->blocks = {value};
      } else {
        return false;
      }
    } else if (flag == "--trials") {
      args->trials = std::atoi(value.c_str());
    } else if (flag == "--trial-episodes") {
      args->trial_episodes = std::atoi(value.c_str());
    } else if (flag == "--search-seed") {
      args->search_seed = std::strtoull(value.c_str(), nullptr, 10);
    } else if (flag == "--strategy") {
      if (value != "smac" && value != "random" && value != "coordinate") return false;
      args->strategy = value;
    } else if (flag == "--reevaluate") {
      args->reevaluate = std::atoi(value.c_str());
    } else if (flag == "--threads") {
      args->threads = std::atoi(value.c_str());
    } else if (flag == "--noise") {
      args->noise = std::atof(value.c_str());
    } else if (flag == "--jitter") {
      args->jitter = std::atof(value.c_str());
    } else if (flag == "--model") {
      args->model = value;
    } else if (flag == "--range") {
      args->ranges.push_back(value);
    } else if (flag == "--threshold") {
      args->threshold = std::atof(value.c_str());
    } else {
      return false;
    }
  }
  return !args->task.empty() && args->demos >= 1 && args->components >= 1 &&
         args->eval_episodes >= 1 && args->trials >= 1 && args->trial_episodes >= 1 &&
         args->reevaluate >= 0 && args->threads >= 0;
}

std::string Percent(double rate) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(1) << 100.0 * rate << " %";
  return out.str();
}

std::string Rate(const EvaluationSummary& s) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(1) << 100.0 * s.success_rate << " % (CI "
      << 100.0 * s.interval.low << "-" << 100.0 * s.interval.high << ")";
  for (const auto& [reason, count] : s.reasons) out << " " << reason << "=" << count;
  return out.str();
}

// The point's distinct evaluations pooled: mean cost and count.
struct PooledPoint {
  Eigen::VectorXd x;
  double total_cost = 0.0;
  int evaluations = 0;
  double mean_cost() const { return total_cost / evaluations; }
};

std::vector<PooledPoint> PoolTrials(const std::vector<std::pair<Eigen::VectorXd, double>>& log) {
  std::vector<PooledPoint> points;
  for (const auto& [update, cost] : log) {
    if (std::isnan(cost)) continue;
    auto same = std::find_if(points.begin(), points.end(),
                             [&](const PooledPoint& p) { return p.x == update; });
    if (same == points.end()) {
      points.push_back({update, 0.0, 0});
      same = points.end() - 1;
    }
    same->total_cost += cost;
    ++same->evaluations;
  }
  return points;
}

// First-improvement coordinate search from the identity update: each
// coordinate in turn is set to its bounds and half-way to them, and a strictly
// better cost moves the current point there. Sweeps repeat until a sweep
// improves nothing or `budget` evaluations are spent. With common seeds the
// cost is deterministic, which this search relies on. Returns the end point.
template <typename Score>
Eigen::VectorXd CoordinateSearch(const UpdateSpace& space, int budget, const Score& score,
                                 std::vector<std::pair<Eigen::VectorXd, double>>* log) {
  Eigen::VectorXd current = space.Identity();
  double current_cost = score(current, 0);
  log->emplace_back(current, current_cost);
  int spent = 1;
  bool improved = true;
  while (improved && spent < budget) {
    improved = false;
    for (int i = 0; i < space.dimension() && spent < budget; ++i) {
      const double centre = space.Identity()(i);
      const double low = space.lower()(i), high = space.upper()(i);
      for (double value : {low, 0.5 * (low + centre), 0.5 * (centre + high), high}) {
        if (spent >= budget) break;
        if (value == current(i)) continue;
        Eigen::VectorXd candidate = current;
        candidate(i) = value;
        const double cost = score(candidate, spent);
        log->emplace_back(candidate, cost);
        ++spent;
        if (!std::isnan(cost) && cost < current_cost) {
          current = candidate;
          current_cost = cost;
          improved = true;
        }
      }
    }
  }
  return current;
}

}  // namespace

int RunCalibrate(int argc, char** argv) {
  Args args;
  if (argc == 2 && std::strcmp(argv[1], "--help") == 0) {
    PrintUsage(std::cout);
    return 0;
  }
  if (!ParseArgs(argc, argv, &args)) {
    PrintUsage(std::cerr);
    return 2;
  }
  const auto start = std::chrono::steady_clock::now();
  MujocoEnvironmentConfig config;
  config.task = DefaultTaskParameters(args.task);
  config.model_path = args.model;
  if (args.threshold > 0.0) config.task.success_threshold = args.threshold;
  for (const std::string& setting : args.ranges) {
    const std::size_t equals = setting.find('=');
    const std::vector<std::string> bounds =
        SplitCommas(equals == std::string::npos ? "" : setting.substr(equals + 1));
    const std::string name = setting.substr(0, equals);
    UniformRange* range = name == "object_x"  ? &config.task.object_x
                          : name == "object_y" ? &config.task.object_y
                          : name == "start_x"  ? &config.task.start_x
                          : name == "start_y"  ? &config.task.start_y
                          : name == "start_z"  ? &config.task.start_z
                                               : nullptr;
    if (range == nullptr || bounds.size() != 2) {
      std::cerr << "calibrate: --range " << setting << " is not NAME=LOW,HIGH\n";
      return 2;
    }
    *range = {std::atof(bounds[0].c_str()), std::atof(bounds[1].c_str())};
  }
  const auto factory = MakeMujocoEnvironmentFactory(config);
  ThreadPoolExecutor executor(args.threads);

  // Demonstrations, as `bopt-gmm demos`: failed attempts are skipped.
  ScriptedDemonstratorOptions operator_options = DefaultDemonstratorOptions(args.task);
  if (args.noise >= 0.0) operator_options.velocity_noise = args.noise;
  if (args.jitter >= 0.0) operator_options.waypoint_jitter = args.jitter;
  const auto environment = factory->Create();
  const auto demonstrator = MakeScriptedDemonstrator(config.task, operator_options);
  std::vector<EpisodeOutcome> recorded;
  int attempts = 0;
  for (; attempts < 3 * args.demos && static_cast<int>(recorded.size()) < args.demos; ++attempts) {
    EpisodeOutcome outcome =
        RunEpisode(*environment, *demonstrator,
                   DeriveSeed(args.demo_seed, static_cast<std::uint64_t>(attempts)),
                   {.record_trajectory = true});
    if (outcome.success()) recorded.push_back(std::move(outcome));
  }
  if (static_cast<int>(recorded.size()) < args.demos) {
    std::cerr << "calibrate: only " << recorded.size() << " of " << args.demos
              << " demonstrations succeeded\n";
    return 1;
  }

  // The base GMM, as `bopt-gmm fit --components K --seed fit-seed`.
  EmOptions em;
  em.num_components = args.components;
  RandomEngine fit_rng(args.fit_seed);
  const EmResult fit = FitGmm(BuildTrainingRows(ToDemonstrations(recorded)), 3, em, fit_rng);
  const std::vector<std::uint64_t> eval_seeds = EpisodeSeeds(args.eval_seed, args.eval_episodes);
  const EvaluationSummary base = EvaluatePolicy(GmrPolicy(fit.gmm), *factory, eval_seeds, executor);
  std::cout << "task " << args.task << ", demo seed " << args.demo_seed << ": " << args.demos
            << " demos in " << attempts << " attempts (noise " << operator_options.velocity_noise
            << " m/s, jitter " << operator_options.waypoint_jitter << " m), K = "
            << args.components << "\n";
  std::cout << "base GMM on " << args.eval_episodes << " held-out episodes: " << Rate(base)
            << std::endl;

  for (const std::string& operators : args.operators) {
    for (const std::string& block : args.blocks) {
      UpdateSpaceOptions space_options;
      space_options.operators = UpdateOperators::Parse(operators);
      space_options.block = block == "cross" ? CovarianceBlock::kCross : CovarianceBlock::kState;
      const UpdateSpace space(fit.gmm, space_options);
      int invalid = 0;
      // Scores one update on the trial's episodes; NaN for an invalid update.
      const auto score = [&](const Eigen::VectorXd& update, int trial) {
        const UpdateResult updated = space.Apply(update);
        if (!updated.valid()) {
          ++invalid;
          return std::numeric_limits<double>::quiet_NaN();
        }
        const std::uint64_t trial_run =
            args.common_seeds ? args.search_seed
                              : DeriveSeed(args.search_seed, static_cast<std::uint64_t>(trial));
        return 1.0 - EvaluatePolicy(GmrPolicy(*updated.gmm), *factory,
                                    EpisodeSeeds(trial_run, args.trial_episodes), executor)
                         .success_rate;
      };
      std::vector<std::pair<Eigen::VectorXd, double>> log;  // (update, cost) per trial
      Eigen::VectorXd recommended;
      if (args.strategy == "coordinate") {
        recommended = CoordinateSearch(space, args.trials, score, &log);
      } else {
        OptimizerOptions optimizer_options;
        optimizer_options.budget = args.trials;
        optimizer_options.strategy =
            args.strategy == "random" ? StrategyKind::kRandom : StrategyKind::kSmac;
        optimizer_options.recommendation.episodes_per_trial = args.trial_episodes;
        Optimizer optimizer(SearchSpace::FromUpdateSpace(space), optimizer_options,
                            args.search_seed);
        for (int t = 0; t < args.trials; ++t) {
          const Proposal proposal = optimizer.Ask();
          const double cost = score(proposal.x, t);
          if (std::isnan(cost)) {
            optimizer.TellFailed(proposal.id);
          } else {
            optimizer.Tell(proposal.id, cost);
          }
          log.emplace_back(proposal.x, cost);
        }
        recommended = optimizer.recommendation().x;
      }

      // Candidates: the recommendation, then the best pooled observed points.
      std::vector<PooledPoint> pooled = PoolTrials(log);
      std::stable_sort(pooled.begin(), pooled.end(), [](const PooledPoint& a, const PooledPoint& b) {
        return a.mean_cost() < b.mean_cost();
      });
      std::vector<std::pair<std::string, Eigen::VectorXd>> candidates = {
          {args.strategy == "coordinate" ? "search end point" : "recommended", recommended}};
      for (const PooledPoint& p : pooled) {
        if (static_cast<int>(candidates.size()) > args.reevaluate) break;
        const bool seen = std::any_of(candidates.begin(), candidates.end(),
                                      [&](const auto& c) { return c.second == p.x; });
        if (seen) continue;
        std::ostringstream label;
        label << "observed " << Percent(1.0 - p.mean_cost()) << " x" << p.evaluations;
        candidates.emplace_back(label.str(), p.x);
      }
      std::cout << operators << " [" << block << ", D = " << space.dimension() << "]: "
                << args.trials << " trials x " << args.trial_episodes << " episodes, "
                << invalid << " invalid; best observed "
                << (pooled.empty() ? std::string("-") : Percent(1.0 - pooled.front().mean_cost()))
                << std::endl;  // flushed: a calibration runs for minutes
      for (const auto& [label, x] : candidates) {
        const UpdateResult updated = space.Apply(x);
        if (!updated.valid()) continue;
        const EvaluationSummary held_out =
            EvaluatePolicy(GmrPolicy(*updated.gmm), *factory, eval_seeds, executor);
        std::cout << "  " << std::left << std::setw(24) << label << " -> held-out "
                  << Rate(held_out) << std::endl;
        if (args.print_updates) {
          std::cout << "    update:";
          for (int i = 0; i < space.dimension(); ++i) {
            std::cout << " " << space.names()[static_cast<std::size_t>(i)] << "="
                      << std::setprecision(4) << std::defaultfloat << x(i);
          }
          std::cout << std::fixed << std::endl;
        }
      }
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::cout << "(" << std::fixed << std::setprecision(1) << seconds << " s wall)\n";
  return 0;
}

}  // namespace boptgmm::bench
