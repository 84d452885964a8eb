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

// Parses all of `text` as a number with std::from_chars.
template <typename T>
bool ParseNumber(std::string_view text, T* value) {
  T parsed{};
  const auto result = std::from_chars(text.data(), text.data() + text.size(), parsed);
  if (result.ec != std::errc() || result.ptr != text.data() + text.size()) return false;
  *value = parsed;
  return true;
}

// The shortest text that reads back to the same double ("0.5", "1e-06").
std::string BoundText(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

// A range bound as people write it: whole numbers in full ("1000000", not
// "1e+06"), others as BoundText.
std::string RangeBoundText(double value) {
  if (value == std::floor(value) && std::fabs(value) < 1e15) {
    return std::to_string(static_cast<long long>(value));
  }
  return BoundText(value);
}

constexpr Choice<CovarianceBlock> kBlockChoices[] = {{"state", CovarianceBlock::kState},
                                                     {"cross", CovarianceBlock::kCross}};
constexpr Choice<VelocityEstimate> kVelocityChoices[] = {
    {"backward", VelocityEstimate::kBackwardDifference},
    {"central", VelocityEstimate::kCentralDifference}};
constexpr Choice<OptimizationMethod> kMethodChoices[] = {
    {"bopt", OptimizationMethod::kBayesian}, {"online-gmm", OptimizationMethod::kOnlineGmm}};
// Stored runs say "smac" for the default strategy (SMAC plus trust-region
// proposals); the name keeps that meaning everywhere.
constexpr Choice<StrategyKind> kStrategyChoices[] = {{"smac", StrategyKind::kSmac},
                                                     {"random", StrategyKind::kRandom}};

}  // namespace

bool FieldInfo::InRange(double value) const {
  const bool above = minimum_excluded ? value > minimum : value >= minimum;
  const bool below = maximum_excluded ? value < maximum : value <= maximum;
  return above && below;
}

std::string FieldInfo::RangeText() const {
  const bool has_minimum = std::isfinite(minimum);
  const bool has_maximum = std::isfinite(maximum);
  if (has_minimum && has_maximum) {
    return std::string("in ") + (minimum_excluded ? "(" : "[") + RangeBoundText(minimum) + ", " +
           RangeBoundText(maximum) + (maximum_excluded ? ")" : "]");
  }
  if (has_minimum) return (minimum_excluded ? "> " : ">= ") + RangeBoundText(minimum);
  if (has_maximum) return (maximum_excluded ? "< " : "<= ") + RangeBoundText(maximum);
  return "finite";
}

FieldInfo FieldInfo::WithKey(std::string new_key) const {
  FieldInfo copy = *this;
  copy.key = std::move(new_key);
  return copy;
}

FieldInfo FieldInfo::WithoutFlag() const {
  FieldInfo copy = *this;
  copy.flag = {};
  return copy;
}

template <>
std::span<const Choice<CovarianceBlock>> ChoicesOf<CovarianceBlock>() {
  return kBlockChoices;
}
template <>
std::span<const Choice<VelocityEstimate>> ChoicesOf<VelocityEstimate>() {
  return kVelocityChoices;
}
template <>
std::span<const Choice<OptimizationMethod>> ChoicesOf<OptimizationMethod>() {
  return kMethodChoices;
}
template <>
std::span<const Choice<StrategyKind>> ChoicesOf<StrategyKind>() {
  return kStrategyChoices;
}

std::string FieldText(int value) { return std::to_string(value); }
std::string FieldText(std::uint64_t value) { return std::to_string(value); }
std::string FieldText(double value) { return BoundText(value); }
std::string FieldText(bool value) { return value ? "true" : "false"; }
std::string FieldText(const std::string& value) { return value; }
std::string FieldText(const std::optional<double>& value) {
  return value ? FieldText(*value) : "none";
}
std::string FieldText(const UpdateOperators& value) { return value.ToString(); }

bool ParseField(std::string_view text, int* value, std::string* expected) {
  *expected = "an integer";
  return ParseNumber(text, value);
}
bool ParseField(std::string_view text, std::uint64_t* value, std::string* expected) {
  *expected = "an unsigned integer";
  return ParseNumber(text, value);
}
bool ParseField(std::string_view text, double* value, std::string* expected) {
  *expected = "a number";
  return ParseNumber(text, value);
}
bool ParseField(std::string_view text, bool* value, std::string* expected) {
  *expected = "true or false";
  if (text != "true" && text != "false") return false;
  *value = text == "true";
  return true;
}
bool ParseField(std::string_view text, std::string* value, std::string*) {
  *value = std::string(text);
  return true;
}
bool ParseField(std::string_view text, std::optional<double>* value, std::string* expected) {
  if (text == "none") {
    value->reset();
    return true;
  }
  double number = 0.0;
  if (!ParseField(text, &number, expected)) {
    *expected = "a number or none";
    return false;
  }
  *value = number;
  return true;
}
bool ParseField(std::string_view text, UpdateOperators* value, std::string* expected) {
  try {
    *value = UpdateOperators::Parse(std::string(text));
    return true;
  } catch (const InvalidArgument& e) {
    *expected = std::string("a list of update operators (") + e.what() + ")";
    return false;
  }
}

ConfigurationReader::ConfigurationReader(const RunConfiguration& configuration) {
  for (const auto& [key, value] : configuration) values_.emplace(key, value);
}

const std::string* ConfigurationReader::Find(const std::string& key, bool required) const {
  const auto it = values_.find(key);
  if (it != values_.end()) return &it->second;
  if (required) throw InvalidArgument("run configuration: key '" + key + "' is missing");
  return nullptr;
}

void ConfigurationReader::Malformed(const std::string& key, const std::string& text,
                                    const std::string& expected) {
  throw InvalidArgument("run configuration: key '" + key + "' = '" + text + "' is not " +
                        expected);
}

const char* ToString(OptimizationMethod method) { return ChoiceName(method).data(); }

OptimizationMethod OptimizationMethodFromString(const std::string& text) {
  if (const auto method = ChoiceNamed<OptimizationMethod>(text)) return *method;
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
  RunConfiguration configuration;
  ConfigurationWriter writer(&configuration);
  OptimizeSettings copy = settings;  // field lists visit mutable structs
  VisitOptimizeFields(copy, writer);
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
  ConfigurationReader reader(configuration);
  OptimizeSettings settings;
  VisitOptimizeFields(settings, reader);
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
  // The flag that sets each settings key, so the user sees what to change.
  FlagOfKey flag_of_key;
  OptimizeSettings defaults;
  VisitOptimizeFields(defaults, flag_of_key);
  std::set<std::string> seen;
  const auto compare = [&](const std::string& key) {
    if (!seen.insert(key).second) return;
    const auto a = ConfigurationValue(stored, key);
    const auto b = ConfigurationValue(requested, key);
    if (a == b) return;
    out << "  " << key << ": stored " << show(a) << ", requested " << show(b);
    const auto flag = flag_of_key.flags().find(key);
    if (flag != flag_of_key.flags().end()) out << " (--" << flag->second << ")";
    out << "\n";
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
