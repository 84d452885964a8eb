#pragma once
// The small CSV dialect of bopt-gmm's files: comma-separated, no quoting, one
// header line, blank lines skipped, surrounding spaces and a trailing '\r'
// ignored. Numbers are parsed and printed locale-independently.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace boptgmm::files_internal {

/// One non-blank line split into fields (views into the text it came from).
struct CsvRow {
  int line = 0;  // 1-based
  std::vector<std::string_view> fields;
};

/// Splits `text` into rows, skipping blank lines.
std::vector<CsvRow> SplitCsv(std::string_view text);

/// "line L, column C (name)"; the name is left out when empty.
std::string CsvLocation(int line, int column, std::string_view name);

/// Throws FileFormatError "<path>: <location>: <detail>".
[[noreturn]] void FailAt(const std::filesystem::path& path, int line, int column,
                         std::string_view name, const std::string& detail);

/// A finite double from the whole field (a leading '+' allowed), or
/// FileFormatError at the given place.
double ParseFiniteNumber(std::string_view field, const std::filesystem::path& path, int line,
                         int column, std::string_view name);

/// The field in double quotes, for messages.
std::string Quote(std::string_view field);

/// True when the whole field is a number (finite or not).
bool LooksLikeNumber(std::string_view field);

/// Appends the shortest decimal form of `value` that parses back to the same
/// double (std::to_chars round-trip guarantee).
void AppendNumber(double value, std::string* out);

/// Checks a row's field count against the header's; throws FileFormatError
/// at the first missing or extra field.
void CheckFieldCount(const CsvRow& row, const std::vector<std::string_view>& header,
                     const std::filesystem::path& path);

}  // namespace boptgmm::files_internal
