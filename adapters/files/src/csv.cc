#include "csv.h"

#include <charconv>
#include <cmath>

#include "boptgmm/adapters/files/file_error.h"

namespace boptgmm::files_internal {
namespace {

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) {
    s.remove_suffix(1);
  }
  return s;
}

bool ParseNumber(std::string_view field, double* value) {
  if (field.size() > 1 && field.front() == '+' && field[1] != '-') field.remove_prefix(1);
  if (field.empty()) return false;
  const char* end = field.data() + field.size();
  const auto [ptr, ec] = std::from_chars(field.data(), end, *value);
  // Out-of-range values (1e400) are rejected like any other non-finite one.
  return ec == std::errc() && ptr == end;
}

}  // namespace

std::string Quote(std::string_view field) {
  // Built by appending: GCC 12 warns falsely (-Wrestrict) on "literal" + string.
  std::string quoted(1, '"');
  quoted += field;
  quoted += '"';
  return quoted;
}

std::vector<CsvRow> SplitCsv(std::string_view text) {
  std::vector<CsvRow> rows;
  int line_number = 0;
  while (!text.empty()) {
    ++line_number;
    const std::size_t newline = text.find('\n');
    std::string_view line = text.substr(0, newline);
    text.remove_prefix(newline == std::string_view::npos ? text.size() : newline + 1);
    line = Trim(line);
    if (line.empty()) continue;
    CsvRow row{.line = line_number, .fields = {}};
    while (true) {
      const std::size_t comma = line.find(',');
      row.fields.push_back(Trim(line.substr(0, comma)));
      if (comma == std::string_view::npos) break;
      line.remove_prefix(comma + 1);
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

std::string CsvLocation(int line, int column, std::string_view name) {
  std::string location = "line " + std::to_string(line) + ", column " + std::to_string(column);
  if (!name.empty()) location += " (" + std::string(name) + ")";
  return location;
}

void FailAt(const std::filesystem::path& path, int line, int column, std::string_view name,
            const std::string& detail) {
  throw FileFormatError(path, CsvLocation(line, column, name) + ": " + detail);
}

double ParseFiniteNumber(std::string_view field, const std::filesystem::path& path, int line,
                         int column, std::string_view name) {
  double value = 0.0;
  if (field.empty()) FailAt(path, line, column, name, "empty field; expected a number");
  if (!ParseNumber(field, &value)) {
    FailAt(path, line, column, name, Quote(field) + " is not a finite number");
  }
  if (!std::isfinite(value)) {
    FailAt(path, line, column, name, Quote(field) + " is not a finite number");
  }
  return value;
}

bool LooksLikeNumber(std::string_view field) {
  double value = 0.0;
  return ParseNumber(field, &value);
}

void AppendNumber(double value, std::string* out) {
  char buffer[32];
  const auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  out->append(buffer, ptr);
}

void CheckFieldCount(const CsvRow& row, const std::vector<std::string_view>& header,
                     const std::filesystem::path& path) {
  const std::size_t have = row.fields.size();
  const std::size_t want = header.size();
  if (have < want) {
    FailAt(path, row.line, static_cast<int>(have) + 1, header[have],
           "missing field; the row has " + std::to_string(have) + " fields, the header " +
               std::to_string(want));
  }
  if (have > want) {
    FailAt(path, row.line, static_cast<int>(want) + 1, "",
           "unexpected extra field; the header has " + std::to_string(want) + " columns");
  }
}

}  // namespace boptgmm::files_internal
