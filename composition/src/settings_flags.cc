#include "settings_flags.h"

#include <cmath>

namespace boptgmm::cli {

std::string FlagHelp(const FieldInfo& info) {
  const std::string range = info.RangeText();
  if (range == "finite") return std::string(info.help);
  return std::string(info.help) + " (" + range + ")";
}

void FlagDeclarer::operator()(const FieldInfo& info, const bool* value) {
  if (info.flag.empty()) return;
  const std::string flag(info.flag);
  // A switch: present means true, so its default must be false.
  options_.add_options()(flag.c_str(), po::bool_switch()->default_value(*value),
                         FlagHelp(info).c_str());
}

bool FlagReader::Given(const FieldInfo& info) const {
  return !info.flag.empty() && in_.values.count(std::string(info.flag)) > 0;
}

const std::string* FlagReader::Text(const FieldInfo& info) const {
  if (!Given(info)) return nullptr;
  return &in_.values[std::string(info.flag)].as<std::string>();
}

void FlagReader::Refuse(const FieldInfo& info, const std::string& text,
                        const std::string& expected) {
  throw UsageError("--" + std::string(info.flag) + " must be " + expected + ", got '" + text +
                   "'");
}

double FlagReader::CheckRange(const FieldInfo& info, double value, const std::string& text) const {
  const std::string flag = "--" + std::string(info.flag);
  RequireFinite(value, flag.c_str());
  if (!info.InRange(value)) throw UsageError(flag + " must be " + info.RangeText() + ", got " + text);
  return value;
}

void FlagReader::operator()(const FieldInfo& info, int* value) const {
  if (!Given(info)) return;
  const int given = in_.values[std::string(info.flag)].as<int>();
  *value = static_cast<int>(CheckRange(info, given, std::to_string(given)));
}

void FlagReader::operator()(const FieldInfo& info, double* value) const {
  if (!Given(info)) return;
  const double given = in_.values[std::string(info.flag)].as<double>();
  *value = CheckRange(info, given, FormatExact(given));
}

void FlagReader::operator()(const FieldInfo& info, std::optional<double>* value) const {
  if (!Given(info)) return;
  const double given = in_.values[std::string(info.flag)].as<double>();
  *value = CheckRange(info, given, FormatExact(given));
}

void FlagReader::operator()(const FieldInfo& info, bool* value) const {
  if (!Given(info)) return;
  *value = in_.values[std::string(info.flag)].as<bool>();
}

void FlagReader::operator()(const FieldInfo& info, std::uint64_t* value) const {
  const std::string* text = Text(info);
  if (text == nullptr) return;
  *value = ParseSeed(*text, ("--" + std::string(info.flag)).c_str());
}

void FlagReader::operator()(const FieldInfo& info, std::string* value) const {
  const std::string* text = Text(info);
  if (text != nullptr) *value = *text;
}

}  // namespace boptgmm::cli
