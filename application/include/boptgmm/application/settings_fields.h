#pragma once
/// @file
/// Field lists of settings structs (Drake's `Serialize(Archive*)` pattern):
/// each field is named once, with its command-line flag, its stored
/// configuration key, its help text and its range; its default is the
/// struct's default member value. A field list is a function template
/// `Visit...Fields(Settings&, Archive&)` calling `archive(info, &member)` per
/// field; archives make flags (composition), write and read the stored run
/// configuration (here) and describe differences. No I/O, no program_options.

#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

#include "boptgmm/application/ports/trial_store.h"
#include "boptgmm/domain/demonstration.h"
#include "boptgmm/domain/em.h"
#include "boptgmm/domain/update_space.h"

namespace boptgmm {

/// How one field of a settings struct is named and bounded.
struct FieldInfo {
  /// The command-line flag without its dashes ("components"); empty when the
  /// field has no flag.
  std::string_view flag = {};
  /// The key of the stored run configuration ("refit.components"); empty when
  /// the field is not stored.
  std::string key = {};
  /// The value's placeholder in --help ("K").
  std::string_view value_name = {};
  /// One line of --help.
  std::string_view help = {};
  /// Closed range of a number (counts are bounded so that a typo cannot start
  /// a job of hours); the bounds are excluded where the flags say so.
  double minimum = -std::numeric_limits<double>::infinity();
  double maximum = std::numeric_limits<double>::infinity();
  bool minimum_excluded = false;
  bool maximum_excluded = false;
  /// False when the key is left out of this configuration (e.g. the
  /// demonstrator's seed of a base policy read from a file); a reader then
  /// takes the key only if present.
  bool stored = true;
  /// False for a flag whose default depends on other flags (it has none of
  /// its own in --help).
  bool flag_has_default = true;

  /// True when `value` is in the range.
  bool InRange(double value) const;
  /// The range as people write it: ">= 1", "in [1, 1000]", "in (0, 1)".
  std::string RangeText() const;
  /// This field under another key (e.g. the shared EmOptions fields under
  /// "refit." and "base.").
  FieldInfo WithKey(std::string new_key) const;
  /// This field without its flag.
  FieldInfo WithoutFlag() const;
};

/// The text of one value of an enum field, as flags and stored runs spell it.
template <typename Enum>
struct Choice {
  std::string_view name;
  Enum value;
};

/// The choices of each enum that appears in a field list (specialised below).
template <typename Enum>
std::span<const Choice<Enum>> ChoicesOf();

template <>
std::span<const Choice<CovarianceBlock>> ChoicesOf<CovarianceBlock>();
template <>
std::span<const Choice<VelocityEstimate>> ChoicesOf<VelocityEstimate>();

/// The name of `value` among its choices.
template <typename Enum>
std::string_view ChoiceName(Enum value) {
  for (const Choice<Enum>& choice : ChoicesOf<Enum>()) {
    if (choice.value == value) return choice.name;
  }
  return "?";
}

/// The choice named `name`, if any.
template <typename Enum>
std::optional<Enum> ChoiceNamed(std::string_view name) {
  for (const Choice<Enum>& choice : ChoicesOf<Enum>()) {
    if (choice.name == name) return choice.value;
  }
  return std::nullopt;
}

/// "a, b or c": the names of an enum's choices, for messages and --help.
template <typename Enum>
std::string ChoiceList() {
  const auto choices = ChoicesOf<Enum>();
  std::string text;
  for (std::size_t i = 0; i < choices.size(); ++i) {
    if (i > 0) text += i + 1 == choices.size() ? " or " : ", ";
    text += choices[i].name;
  }
  return text;
}

/// The stored text of a field's value: integers in decimal, doubles as the
/// shortest text that reads back to the same double, booleans as
/// true/false, an unset optional as "none", enums by their choice name.
std::string FieldText(int value);
std::string FieldText(std::uint64_t value);
std::string FieldText(double value);
std::string FieldText(bool value);
std::string FieldText(const std::string& value);
std::string FieldText(const std::optional<double>& value);
std::string FieldText(const UpdateOperators& value);
template <typename Enum>
  requires std::is_enum_v<Enum>
std::string FieldText(Enum value) {
  return std::string(ChoiceName(value));
}

/// Parses `text` as a field's value; false (and *value unchanged) when it
/// does not parse, with what was expected in *expected.
bool ParseField(std::string_view text, int* value, std::string* expected);
bool ParseField(std::string_view text, std::uint64_t* value, std::string* expected);
bool ParseField(std::string_view text, double* value, std::string* expected);
bool ParseField(std::string_view text, bool* value, std::string* expected);
bool ParseField(std::string_view text, std::string* value, std::string* expected);
bool ParseField(std::string_view text, std::optional<double>* value, std::string* expected);
bool ParseField(std::string_view text, UpdateOperators* value, std::string* expected);
template <typename Enum>
  requires std::is_enum_v<Enum>
bool ParseField(std::string_view text, Enum* value, std::string* expected) {
  const std::optional<Enum> parsed = ChoiceNamed<Enum>(text);
  if (!parsed) {
    *expected = ChoiceList<Enum>();
    return false;
  }
  *value = *parsed;
  return true;
}

// ---------------------------------------------------------------------------
// Field lists of the domain's option structs (the domain stays unaware).

/// EmOptions: K, iterations, tolerance, regularisation, restarts. Keys are
/// bare ("components"); callers prefix them (FieldInfo::WithKey).
template <typename Archive>
void VisitEmFields(EmOptions& em, Archive& archive, const std::string& key_prefix) {
  archive(FieldInfo{.flag = "components", .key = key_prefix + "components", .value_name = "K",
                    .help = "GMM components", .minimum = 1, .maximum = 10000},
          &em.num_components);
  archive(FieldInfo{.flag = "max-iter", .key = key_prefix + "max_iter", .value_name = "N",
                    .help = "EM iterations per initialisation", .minimum = 1, .maximum = 1e6},
          &em.max_iter);
  archive(FieldInfo{.flag = "tol", .key = key_prefix + "tol", .value_name = "T",
                    .help = "stop EM when the mean log-likelihood changes by less",
                    .minimum = 0, .minimum_excluded = true},
          &em.tol);
  archive(FieldInfo{.flag = "reg-covar", .key = key_prefix + "reg_covar", .value_name = "R",
                    .help = "added to every covariance diagonal (EM regularisation)",
                    .minimum = 0},
          &em.reg_covar);
  archive(FieldInfo{.flag = "n-init", .key = key_prefix + "n_init", .value_name = "N",
                    .help = "EM initialisations; the best log-likelihood wins", .minimum = 1,
                    .maximum = 1000},
          &em.n_init);
}

/// The one EmOptions field whose bare key is `name` ("reg_covar"), under
/// `key_prefix`, stored only when `stored`: for lists that record a subset
/// of the EM options in an order of their own.
template <typename Archive>
void VisitEmField(EmOptions& em, Archive& archive, const std::string& key_prefix,
                  std::string_view name, bool stored = true) {
  const std::string key = key_prefix + std::string(name);
  const auto pick = [&](const FieldInfo& info, auto* value) {
    if (info.key != key) return;
    FieldInfo chosen = info;
    chosen.stored = stored;
    archive(chosen, value);
  };
  VisitEmFields(em, pick, key_prefix);
}

/// TrainingRowOptions: how velocities are estimated from positions.
template <typename Archive>
void VisitTrainingRowFields(TrainingRowOptions& rows, Archive& archive,
                            const std::string& key_prefix) {
  archive(FieldInfo{.flag = "velocity-estimate", .key = key_prefix + "velocity_estimate",
                    .value_name = "HOW",
                    .help = "backward or central differences when the CSV has no vx,vy,vz"},
          &rows.velocity_estimate);
}

/// UpdateSpaceOptions: operators, block, bounds.
template <typename Archive>
void VisitUpdateSpaceFields(UpdateSpaceOptions& update, Archive& archive) {
  archive(FieldInfo{.flag = "update", .key = "update", .value_name = "OPS",
                    .help = "update operators joined by '+': weights, means, eig, rxyz, rank1"},
          &update.operators);
  archive(FieldInfo{.flag = "block", .key = "update.block", .value_name = "B",
                    .help = "covariance block of eig/rxyz/rank1: state (Σ_s) or cross (Σ_ṡs)"},
          &update.block);
  archive(FieldInfo{.flag = "weight-bound", .key = "update.weight_bound", .value_name = "W",
                    .help = "weights update bound", .minimum = 0, .minimum_excluded = true},
          &update.weight_bound);
  archive(FieldInfo{.flag = "", .key = "update.weight_floor", .help = "weights floor",
                    .minimum = 0, .minimum_excluded = true},
          &update.weight_floor);
  archive(FieldInfo{.flag = "mean-bound", .key = "update.mean_bound", .value_name = "M",
                    .help = "means update bound (m)", .minimum = 0, .minimum_excluded = true},
          &update.mean_bound);
  archive(FieldInfo{.flag = "means-include-velocity", .key = "update.means_include_velocity",
                    .help = "means also shift the velocity part"},
          &update.means_include_velocity);
  archive(FieldInfo{.flag = "", .key = "update.velocity_mean_bound",
                    .help = "velocity means update bound (m/s)", .minimum = 0,
                    .minimum_excluded = true},
          &update.velocity_mean_bound);
  archive(FieldInfo{.flag = "sigma", .key = "update.sigma", .value_name = "S",
                    .help = "eig factors in [1-S, 1+S], rotations in [-S, S] rad", .minimum = 0,
                    .minimum_excluded = true},
          &update.sigma);
}

// ---------------------------------------------------------------------------
// Archives over the stored run configuration.

/// Appends every stored field as (key, FieldText(value)), in field order.
class ConfigurationWriter {
 public:
  explicit ConfigurationWriter(RunConfiguration* out) : out_(out) {}
  template <typename T>
  void operator()(const FieldInfo& info, const T* value) {
    if (info.key.empty() || !info.stored) return;
    out_->emplace_back(info.key, FieldText(*value));
  }

 private:
  RunConfiguration* out_;
};

/// Reads every stored field back from a configuration. A field whose
/// FieldInfo::stored is false is read only when its key is there.
/// @throws InvalidArgument naming the key when a key is missing or its
///         value does not parse.
class ConfigurationReader {
 public:
  explicit ConfigurationReader(const RunConfiguration& configuration);
  template <typename T>
  void operator()(const FieldInfo& info, T* value) const {
    if (info.key.empty()) return;
    const std::string* text = Find(info.key, info.stored);
    if (text == nullptr) return;
    std::string expected;
    if (!ParseField(*text, value, &expected)) Malformed(info.key, *text, expected);
  }

 private:
  const std::string* Find(const std::string& key, bool required) const;
  [[noreturn]] static void Malformed(const std::string& key, const std::string& text,
                                     const std::string& expected);
  std::map<std::string, std::string> values_;
};

/// Collects key -> flag for every field with both (for messages that tell
/// the user which flag sets a stored key).
class FlagOfKey {
 public:
  template <typename T>
  void operator()(const FieldInfo& info, const T*) {
    if (!info.key.empty() && !info.flag.empty()) flags_.emplace(info.key, std::string(info.flag));
  }
  const std::map<std::string, std::string>& flags() const { return flags_; }

 private:
  std::map<std::string, std::string> flags_;
};

}  // namespace boptgmm
