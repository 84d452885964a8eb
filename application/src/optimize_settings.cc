#include "boptgmm/application/optimize_settings.h"

#include <charconv>
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <system_error>

#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/random.h"

namespace boptgmm {
namespace {

// Shortest text that reads back to the same double (std::to_chars), so the
// stored configuration is both readable and exact.
std::string Exact(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

std::string Bool(bool value) { return value ? "true" : "false"; }

const char* BlockName(CovarianceBlock block) {
  return block == CovarianceBlock::kState ? "state" : "cross";
}

const char* StrategyName(StrategyKind strategy) {
  return strategy == StrategyKind::kSmac ? "smac" : "random";
}

const char* VelocityName(VelocityEstimate estimate) {
  return estimate == VelocityEstimate::kBackwardDifference ? "backward" : "central";
}

// Looks keys up once each and reports the first missing or malformed one.
class Reader {
 public:
  explicit Reader(const RunConfiguration& configuration) {
    for (const auto& [key, value] : configuration) values_.emplace(key, value);
  }

  const std::string& Text(const std::string& key) const {
    const auto it = values_.find(key);
    if (it == values_.end()) {
      throw InvalidArgument("run configuration: key '" + key + "' is missing");
    }
    return it->second;
  }

  double Double(const std::string& key) const {
    const std::string& text = Text(key);
    double value = 0.0;
    const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
    if (result.ec != std::errc() || result.ptr != text.data() + text.size()) {
      Malformed(key, text, "a number");
    }
    return value;
  }

  std::uint64_t Unsigned(const std::string& key) const {
    const std::string& text = Text(key);
    std::uint64_t value = 0;
    const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
    if (result.ec != std::errc() || result.ptr != text.data() + text.size()) {
      Malformed(key, text, "an unsigned integer");
    }
    return value;
  }

  int Int(const std::string& key) const {
    const std::string& text = Text(key);
    int value = 0;
    const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
    if (result.ec != std::errc() || result.ptr != text.data() + text.size()) {
      Malformed(key, text, "an integer");
    }
    return value;
  }

  bool Bool(const std::string& key) const {
    const std::string& text = Text(key);
    if (text == "true") return true;
    if (text == "false") return false;
    Malformed(key, text, "true or false");
  }

  [[noreturn]] static void Malformed(const std::string& key, const std::string& text,
                                     const char* expected) {
    throw InvalidArgument("run configuration: key '" + key + "' = '" + text + "' is not " +
                          expected);
  }

 private:
  std::map<std::string, std::string> values_;
};

}  // namespace

const char* ToString(OptimizationMethod method) {
  return method == OptimizationMethod::kBayesian ? "bopt" : "online-gmm";
}

OptimizationMethod OptimizationMethodFromString(const std::string& text) {
  if (text == "bopt") return OptimizationMethod::kBayesian;
  if (text == "online-gmm") return OptimizationMethod::kOnlineGmm;
  throw InvalidArgument("unknown method '" + text + "' (known: bopt, online-gmm)");
}

UpdateSpaceOptions OptimizeSettings::DefaultUpdateSpace() {
  UpdateSpaceOptions options;
  options.operators = UpdateOperators::Parse("means+eig");
  options.block = CovarianceBlock::kCross;
  return options;
}

bool OptimizeSettings::IsValid(std::string* error) const {
  std::ostringstream why;
  if (task.empty()) {
    why << "task is empty";
  } else if (episodes_per_trial < 1) {
    why << "episodes per trial = " << episodes_per_trial << " (need >= 1)";
  } else if (training_episodes < episodes_per_trial) {
    why << "training episodes = " << training_episodes << " is below one trial of "
        << episodes_per_trial;
  } else if (deep_eval_episodes < 1) {
    why << "deep evaluation episodes = " << deep_eval_episodes << " (need >= 1)";
  } else if (target_success && !(*target_success > 0.0 && *target_success <= 1.0)) {
    why << "target success = " << *target_success << " (need 0 < target <= 1)";
  } else if (!(recommendation_confidence > 0.0 && recommendation_confidence < 1.0)) {
    why << "recommendation confidence = " << recommendation_confidence << " (need 0 < c < 1)";
  } else if (!(recommendation_prior_strength > 0.0) || !std::isfinite(recommendation_prior_strength)) {
    why << "recommendation prior strength = " << recommendation_prior_strength << " (need > 0)";
  } else if (online_eval_interval < 1) {
    why << "online evaluation interval = " << online_eval_interval << " (need >= 1)";
  } else {
    std::string inner;
    if (!update.IsValid(&inner)) {
      why << "update space: " << inner;
    } else if (!refit_em.IsValid(&inner)) {
      why << "refit EM options: " << inner;
    }
  }
  const std::string message = why.str();
  if (error != nullptr) *error = message;
  return message.empty();
}

RunConfiguration ToConfiguration(const OptimizeSettings& settings, const RunConfiguration& extra) {
  const UpdateSpaceOptions& update = settings.update;
  const EmOptions& em = settings.refit_em;
  RunConfiguration configuration = {
      {"method", ToString(settings.method)},
      {"task", settings.task},
      {"seed", std::to_string(settings.seed)},
      {"episodes", std::to_string(settings.training_episodes)},
      {"eval_episodes", std::to_string(settings.episodes_per_trial)},
      {"deep_eval_episodes", std::to_string(settings.deep_eval_episodes)},
      {"target", settings.target_success ? Exact(*settings.target_success) : "none"},
      {"update", update.operators.ToString()},
      {"update.block", BlockName(update.block)},
      {"update.weight_bound", Exact(update.weight_bound)},
      {"update.weight_floor", Exact(update.weight_floor)},
      {"update.mean_bound", Exact(update.mean_bound)},
      {"update.means_include_velocity", Bool(update.means_include_velocity)},
      {"update.velocity_mean_bound", Exact(update.velocity_mean_bound)},
      {"update.sigma", Exact(update.sigma)},
      {"strategy", StrategyName(settings.strategy)},
      {"recommendation.confidence", Exact(settings.recommendation_confidence)},
      {"recommendation.prior_strength", Exact(settings.recommendation_prior_strength)},
      {"online.eval_interval", std::to_string(settings.online_eval_interval)},
      {"refit.components", std::to_string(em.num_components)},
      {"refit.max_iter", std::to_string(em.max_iter)},
      {"refit.tol", Exact(em.tol)},
      {"refit.reg_covar", Exact(em.reg_covar)},
      {"refit.n_init", std::to_string(em.n_init)},
      {"refit.velocity_estimate", VelocityName(settings.refit_rows.velocity_estimate)},
  };
  std::set<std::string> keys;
  for (const auto& entry : configuration) keys.insert(entry.first);
  for (const auto& entry : extra) {
    if (!keys.insert(entry.first).second) {
      throw InvalidArgument("run configuration: key '" + entry.first + "' given twice");
    }
    configuration.push_back(entry);
  }
  return configuration;
}

OptimizeSettings SettingsFromConfiguration(const RunConfiguration& configuration) {
  const Reader in(configuration);
  OptimizeSettings settings;
  settings.method = OptimizationMethodFromString(in.Text("method"));
  settings.task = in.Text("task");
  settings.seed = in.Unsigned("seed");
  settings.training_episodes = in.Int("episodes");
  settings.episodes_per_trial = in.Int("eval_episodes");
  settings.deep_eval_episodes = in.Int("deep_eval_episodes");
  if (in.Text("target") != "none") settings.target_success = in.Double("target");
  UpdateSpaceOptions& update = settings.update;
  update.operators = UpdateOperators::Parse(in.Text("update"));
  const std::string& block = in.Text("update.block");
  if (block != "state" && block != "cross") Reader::Malformed("update.block", block, "state or cross");
  update.block = block == "state" ? CovarianceBlock::kState : CovarianceBlock::kCross;
  update.weight_bound = in.Double("update.weight_bound");
  update.weight_floor = in.Double("update.weight_floor");
  update.mean_bound = in.Double("update.mean_bound");
  update.means_include_velocity = in.Bool("update.means_include_velocity");
  update.velocity_mean_bound = in.Double("update.velocity_mean_bound");
  update.sigma = in.Double("update.sigma");
  const std::string& strategy = in.Text("strategy");
  if (strategy != "smac" && strategy != "random") {
    Reader::Malformed("strategy", strategy, "smac or random");
  }
  settings.strategy = strategy == "smac" ? StrategyKind::kSmac : StrategyKind::kRandom;
  settings.recommendation_confidence = in.Double("recommendation.confidence");
  settings.recommendation_prior_strength = in.Double("recommendation.prior_strength");
  settings.online_eval_interval = in.Int("online.eval_interval");
  settings.refit_em.num_components = in.Int("refit.components");
  settings.refit_em.max_iter = in.Int("refit.max_iter");
  settings.refit_em.tol = in.Double("refit.tol");
  settings.refit_em.reg_covar = in.Double("refit.reg_covar");
  settings.refit_em.n_init = in.Int("refit.n_init");
  const std::string& velocity = in.Text("refit.velocity_estimate");
  if (velocity != "backward" && velocity != "central") {
    Reader::Malformed("refit.velocity_estimate", velocity, "backward or central");
  }
  settings.refit_rows.velocity_estimate = velocity == "backward"
                                              ? VelocityEstimate::kBackwardDifference
                                              : VelocityEstimate::kCentralDifference;
  return settings;
}

std::optional<std::string> ConfigurationValue(const RunConfiguration& configuration,
                                              const std::string& key) {
  for (const auto& [k, v] : configuration) {
    if (k == key) return v;
  }
  return std::nullopt;
}

std::string DescribeDifference(const RunConfiguration& stored, const RunConfiguration& requested) {
  std::ostringstream out;
  const auto show = [](const std::optional<std::string>& value) {
    return value ? "'" + *value + "'" : std::string("(absent)");
  };
  std::set<std::string> seen;
  const auto compare = [&](const std::string& key) {
    if (!seen.insert(key).second) return;
    const auto a = ConfigurationValue(stored, key);
    const auto b = ConfigurationValue(requested, key);
    if (a != b) out << "  " << key << ": stored " << show(a) << ", requested " << show(b) << "\n";
  };
  for (const auto& entry : stored) compare(entry.first);
  for (const auto& entry : requested) compare(entry.first);
  return out.str();
}

// Stream numbers of DeriveSeed(run seed, ·); never reuse one for another
// purpose, or stored runs stop reproducing.
namespace {
constexpr std::uint64_t kTrainingStream = 1;
constexpr std::uint64_t kHeldOutStream = 2;
constexpr std::uint64_t kOptimizerStream = 3;
constexpr std::uint64_t kRefitStream = 4;
}  // namespace

std::uint64_t TrainingEpisodeSeed(std::uint64_t run_seed, int trial, int index) {
  return DeriveSeed(DeriveSeed(DeriveSeed(run_seed, kTrainingStream), static_cast<std::uint64_t>(trial)),
                    static_cast<std::uint64_t>(index));
}
std::uint64_t HeldOutEpisodeSeed(std::uint64_t run_seed, int index) {
  return DeriveSeed(HeldOutSeed(run_seed), static_cast<std::uint64_t>(index));
}
std::uint64_t HeldOutSeed(std::uint64_t run_seed) { return DeriveSeed(run_seed, kHeldOutStream); }
std::uint64_t OptimizerSeed(std::uint64_t run_seed) {
  return DeriveSeed(run_seed, kOptimizerStream);
}
std::uint64_t RefitSeed(std::uint64_t run_seed, int batch) {
  return DeriveSeed(DeriveSeed(run_seed, kRefitStream), static_cast<std::uint64_t>(batch));
}

}  // namespace boptgmm
