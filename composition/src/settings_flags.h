#pragma once
// Archives that turn the application's field lists (settings_fields.h) into
// command-line flags (and so config-file keys) and read them back, so that
// each setting's flag, help, default and range are written once.

#include <cstdint>
#include <optional>
#include <set>
#include <string>

#include "boptgmm/application/settings_fields.h"
#include "cli.h"

namespace boptgmm::cli {

/// "GMM components (in [1, 10000])": the field's help and its range.
std::string FlagHelp(const FieldInfo& info);

/// Declares one option per field that has a flag, with the field's current
/// value (visit a default-constructed struct) as its default, written as a
/// person writes it (0.1, 1e-06).
class FlagDeclarer {
 public:
  /// Flags in `required` get no default and must be given.
  explicit FlagDeclarer(po::options_description& options, std::set<std::string> required = {})
      : options_(options), required_(std::move(required)) {}

  void operator()(const FieldInfo& info, const int* value) {
    if (info.flag.empty()) return;
    auto* semantic = po::value<int>()->value_name(std::string(info.value_name));
    Add(info, semantic, [&] { semantic->default_value(*value); });
  }
  void operator()(const FieldInfo& info, const double* value) {
    if (info.flag.empty()) return;
    auto* semantic = po::value<double>()->value_name(std::string(info.value_name));
    Add(info, semantic, [&] { semantic->default_value(*value, Format(*value)); });
  }
  void operator()(const FieldInfo& info, const std::optional<double>*) {
    if (info.flag.empty()) return;
    Add(info, po::value<double>()->value_name(std::string(info.value_name)), [] {});
  }
  void operator()(const FieldInfo& info, const bool* value);
  template <typename T>
  void operator()(const FieldInfo& info, const T* value) {
    // Text flags: strings, seeds (Boost would wrap "-1" around), operator
    // lists and enums.
    if (info.flag.empty()) return;
    auto* semantic = po::value<std::string>()->value_name(std::string(info.value_name));
    Add(info, semantic, [&] { semantic->default_value(FieldText(*value)); });
  }

 private:
  template <typename Semantic, typename SetDefault>
  void Add(const FieldInfo& info, Semantic* semantic, SetDefault set_default) {
    const std::string flag(info.flag);
    if (required_.count(flag)) {
      semantic->required();
    } else if (info.flag_has_default) {
      set_default();
    }
    options_.add_options()(flag.c_str(), semantic, FlagHelp(info).c_str());
  }

  po::options_description& options_;
  std::set<std::string> required_;
};

/// Reads every flag of a field list that the command line or the config
/// file gave (or defaulted) into the struct, checking each value's range.
/// @throws UsageError naming the flag as typed ("--demo-count must be in
///         [1, 1000], got 100000000").
class FlagReader {
 public:
  explicit FlagReader(const Invocation& in) : in_(in) {}

  void operator()(const FieldInfo& info, int* value) const;
  void operator()(const FieldInfo& info, double* value) const;
  void operator()(const FieldInfo& info, std::optional<double>* value) const;
  void operator()(const FieldInfo& info, bool* value) const;
  void operator()(const FieldInfo& info, std::uint64_t* value) const;
  void operator()(const FieldInfo& info, std::string* value) const;
  template <typename T>
  void operator()(const FieldInfo& info, T* value) const {
    // Enums and operator lists: parsed from their text.
    const std::string* text = Text(info);
    if (text == nullptr) return;
    std::string expected;
    if (!ParseField(*text, value, &expected)) Refuse(info, *text, expected);
  }

 private:
  // The flag's text, or null when the field has no flag or it was not given.
  const std::string* Text(const FieldInfo& info) const;
  bool Given(const FieldInfo& info) const;
  // `value` if finite and in range; `text` is how the message shows it.
  double CheckRange(const FieldInfo& info, double value, const std::string& text) const;
  [[noreturn]] static void Refuse(const FieldInfo& info, const std::string& text,
                                  const std::string& expected);

  const Invocation& in_;
};

}  // namespace boptgmm::cli
