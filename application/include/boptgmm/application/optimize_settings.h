#pragma once
/// @file
/// The settings of an optimisation run and their canonical stored form.

#include <cstdint>
#include <optional>
#include <string>

#include "boptgmm/application/ports/trial_store.h"
#include "boptgmm/application/settings_fields.h"
#include "boptgmm/domain/demonstration.h"
#include "boptgmm/domain/em.h"
#include "boptgmm/domain/optimizer/optimizer.h"
#include "boptgmm/domain/update_space.h"

namespace boptgmm {

/// How a run improves its policy.
enum class OptimizationMethod {
  /// Bayesian optimisation over an update space of the base GMM (the paper's
  /// method).
  kBayesian,
  /// The paper's naive baseline: after each batch of episodes, refit the GMM
  /// by EM on the demonstrations plus every successful rollout so far.
  kOnlineGmm,
};

/// "bopt" or "online-gmm".
const char* ToString(OptimizationMethod method);
/// The inverse of ToString. @throws InvalidArgument for any other text.
OptimizationMethod OptimizationMethodFromString(const std::string& text);

/// Everything that determines what an optimisation run does. Together with
/// the base policy (and, for kOnlineGmm, the demonstrations) and the task,
/// these settings make a simulated run bit-reproducible.
struct OptimizeSettings {
  OptimizationMethod method = OptimizationMethod::kBayesian;
  /// The task's name, as recorded (the caller provides its environments).
  std::string task = "drawer";
  /// The update space of kBayesian. Default: means+eig on the cross block,
  /// the best single choice over the three tasks in docs/tasks.md.
  UpdateSpaceOptions update = DefaultUpdateSpace();
  /// The optimiser's strategy (kBayesian).
  StrategyKind strategy = StrategyKind::kSmac;
  /// The recommendation rule's one-sided confidence that a point beats the
  /// base before it becomes the incumbent, in (0, 1), and the weight (in
  /// episodes) of the prior that centres every point on the base's success
  /// rate, > 0 (RecommendationOptions; kBayesian).
  double recommendation_confidence = 0.95;
  double recommendation_prior_strength = 16.0;
  /// Training-episode budget: trials run while another whole trial fits.
  int training_episodes = 500;
  /// Episodes per trial (j); the trial's cost is 1 − successes / j.
  int episodes_per_trial = 8;
  /// Episodes of each deep evaluation (held-out seeds, same for every one).
  int deep_eval_episodes = 50;
  /// Stop once a deep-evaluated policy (the base included) reaches this
  /// success rate.
  std::optional<double> target_success;
  /// kOnlineGmm: deep-evaluate the current model after every this many
  /// batches (and after the last).
  int online_eval_interval = 5;
  /// kOnlineGmm: the EM settings of every refit, and how rollouts become
  /// training rows.
  EmOptions refit_em;
  TrainingRowOptions refit_rows;
  /// The run seed: training episodes, held-out episodes, the optimiser and
  /// refits each draw from their own stream derived from it.
  std::uint64_t seed = 0;

  static UpdateSpaceOptions DefaultUpdateSpace();

  /// Trials the budget allows: training_episodes / episodes_per_trial.
  int max_trials() const { return training_episodes / episodes_per_trial; }

  /// True when every field is in range; otherwise false with a message
  /// naming the field and value in *error.
  bool IsValid(std::string* error) const;
};

template <>
std::span<const Choice<OptimizationMethod>> ChoicesOf<OptimizationMethod>();
/// The optimiser's strategies by the one name each has everywhere (flags,
/// the benchmark, docs and stored runs): "smac" is SMAC's random-forest BO
/// with the trust-region proposals of OptimizerOptions (the default),
/// "random" random search. (The benchmark's SMAC3-exact variant,
/// OptimizerOptions::Smac(), is "smac-exact"; runs cannot use it.)
template <>
std::span<const Choice<StrategyKind>> ChoicesOf<StrategyKind>();

/// Skips the flags of a field list (fields that are stored, but set from
/// other flags, like the refit's EM options that copy the base fit's).
template <typename Archive>
class WithoutFlags {
 public:
  explicit WithoutFlags(Archive& inner) : inner_(inner) {}
  template <typename T>
  void operator()(const FieldInfo& info, T* value) {
    inner_(info.WithoutFlag(), value);
  }

 private:
  Archive& inner_;
};

/// The field list of OptimizeSettings, in the order of the stored
/// configuration (which must never change: stored runs compare by it).
template <typename Archive>
void VisitOptimizeFields(OptimizeSettings& s, Archive& archive) {
  archive(FieldInfo{.key = "method", .help = "bopt or online-gmm"}, &s.method);
  archive(FieldInfo{.flag = "task", .key = "task", .value_name = "T",
                    .help = "hatch, drawer or door"},
          &s.task);
  archive(FieldInfo{.flag = "seed", .key = "seed", .value_name = "S", .help = "run seed"},
          &s.seed);
  archive(FieldInfo{.flag = "episodes", .key = "episodes", .value_name = "N",
                    .help = "training-episode budget", .minimum = 1, .maximum = 1e6},
          &s.training_episodes);
  archive(FieldInfo{.flag = "eval-episodes", .key = "eval_episodes", .value_name = "J",
                    .help = "episodes per trial", .minimum = 1, .maximum = 10000},
          &s.episodes_per_trial);
  archive(FieldInfo{.flag = "deep-eval-episodes", .key = "deep_eval_episodes", .value_name = "M",
                    .help = "held-out episodes of each deep evaluation", .minimum = 1,
                    .maximum = 100000},
          &s.deep_eval_episodes);
  archive(FieldInfo{.flag = "target", .key = "target", .value_name = "P",
                    .help = "stop once a deep-evaluated policy (the base included) reaches this success rate",
                    .minimum = 0, .maximum = 1, .minimum_excluded = true},
          &s.target_success);
  VisitUpdateSpaceFields(s.update, archive);
  archive(FieldInfo{.flag = "strategy", .key = "strategy", .value_name = "S",
                    .help = "smac (random-forest BO with trust-region proposals) or random "
                            "(random search)"},
          &s.strategy);
  archive(FieldInfo{.flag = "confidence", .key = "recommendation.confidence", .value_name = "C",
                    .help = "confidence that a point beats the base before it becomes the "
                            "incumbent",
                    .minimum = 0, .maximum = 1, .minimum_excluded = true,
                    .maximum_excluded = true},
          &s.recommendation_confidence);
  archive(FieldInfo{.flag = "prior-strength", .key = "recommendation.prior_strength",
                    .value_name = "E",
                    .help = "weight in episodes of the prior centring every point on the base's "
                            "success rate",
                    .minimum = 0, .minimum_excluded = true},
          &s.recommendation_prior_strength);
  archive(FieldInfo{.flag = "online-eval-interval", .key = "online.eval_interval",
                    .value_name = "B", .help = "online-gmm: deep-evaluate after every B batches",
                    .minimum = 1, .maximum = 100000},
          &s.online_eval_interval);
  WithoutFlags<Archive> stored_only(archive);
  VisitEmFields(s.refit_em, stored_only, "refit.");
  VisitTrainingRowFields(s.refit_rows, stored_only, "refit.");
}

/// The canonical configuration of `settings`, followed by `extra` entries
/// the caller records (e.g. where the base policy came from). Keys of
/// `extra` must not repeat the settings' own keys.
/// @throws InvalidArgument for a repeated key.
RunConfiguration ToConfiguration(const OptimizeSettings& settings,
                                 const RunConfiguration& extra = {});

/// The settings stored in `configuration` (unknown keys are ignored: they
/// are the caller's extras).
/// @throws InvalidArgument naming the key when a settings key is missing or
///         its value does not parse.
OptimizeSettings SettingsFromConfiguration(const RunConfiguration& configuration);

/// The value of `key` in `configuration`, if present.
std::optional<std::string> ConfigurationValue(const RunConfiguration& configuration,
                                              const std::string& key);

/// One line per differing key, "  key: stored 'a', requested 'b'" (a missing
/// key shows as "(absent)"), followed by " (--flag)" for a settings key that
/// a flag sets; empty when the two are equal.
std::string DescribeDifference(const RunConfiguration& stored, const RunConfiguration& requested);

/// The run seed's independent streams.
std::uint64_t TrainingEpisodeSeed(std::uint64_t run_seed, int trial, int index);
std::uint64_t HeldOutEpisodeSeed(std::uint64_t run_seed, int index);
/// The seed S with HeldOutEpisodeSeed(run_seed, i) = EpisodeSeeds(S, n)[i], so
/// that `bopt-gmm evaluate --seed S` runs a run's held-out episodes.
std::uint64_t HeldOutSeed(std::uint64_t run_seed);
std::uint64_t OptimizerSeed(std::uint64_t run_seed);
std::uint64_t RefitSeed(std::uint64_t run_seed, int batch);

}  // namespace boptgmm
