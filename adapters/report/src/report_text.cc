#include "report_text.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>

#include "boptgmm/domain/errors.h"

namespace boptgmm::report_text {
namespace {

std::string NonFinite(double value) {
  return std::isnan(value) ? "nan" : (value > 0 ? "inf" : "-inf");
}

// Display width of UTF-8 text: continuation bytes (10xxxxxx) do not count, so
// "95 %" and names with accents line up.
std::size_t Width(std::string_view text) {
  std::size_t width = 0;
  for (const char c : text) {
    if ((static_cast<unsigned char>(c) & 0xC0) != 0x80) ++width;
  }
  return width;
}

}  // namespace

std::string Exact(double value) {
  if (!std::isfinite(value)) return NonFinite(value);
  char buffer[64];
  const auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, ptr);
}

std::string Fixed(double value, int decimals) {
  if (!std::isfinite(value)) return NonFinite(value);
  char buffer[400];  // |value| < 1e308 with a few decimals always fits
  const auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof(buffer), value,
                                       std::chars_format::fixed, decimals);
  if (ec != std::errc()) return Exact(value);
  std::string text(buffer, ptr);
  // "-0.00" reads as a sign error in a plot or a table.
  if (text.find_first_not_of("-0.") == std::string::npos && text[0] == '-') text.erase(0, 1);
  return text;
}

std::string Percent(double rate) { return Fixed(100.0 * rate, 1) + " %"; }

std::string PercentWithInterval(const SuccessEstimate& success) {
  return Percent(success.rate) + " [" + Fixed(100.0 * success.interval.low, 1) + ", " +
         Fixed(100.0 * success.interval.high, 1) + "]";
}

std::string JoinExact(const Eigen::VectorXd& values) {
  std::string text;
  for (Eigen::Index i = 0; i < values.size(); ++i) {
    if (i) text += ' ';
    text += Exact(values(i));
  }
  return text;
}

std::string CsvField(std::string_view field) {
  if (field.find_first_of(",\"\r\n") == std::string_view::npos) return std::string(field);
  std::string quoted = "\"";
  for (const char c : field) {
    if (c == '"') quoted += '"';
    quoted += c;
  }
  quoted += '"';
  return quoted;
}

std::string CsvRow(const std::vector<std::string>& fields) {
  std::string row;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (i) row += ',';
    row += CsvField(fields[i]);
  }
  row += '\n';
  return row;
}

std::string AlignedTable(const std::vector<std::string>& header,
                         const std::vector<Align>& align,
                         const std::vector<std::vector<std::string>>& rows) {
  const std::size_t columns = header.size();
  if (align.size() != columns) {
    throw InvalidArgument("AlignedTable: " + std::to_string(align.size()) +
                          " alignments for " + std::to_string(columns) + " columns");
  }
  std::vector<std::size_t> widths(columns);
  for (std::size_t c = 0; c < columns; ++c) widths[c] = Width(header[c]);
  for (const auto& row : rows) {
    if (row.size() != columns) {
      throw InvalidArgument("AlignedTable: a row has " + std::to_string(row.size()) +
                            " cells, the header " + std::to_string(columns));
    }
    for (std::size_t c = 0; c < columns; ++c) widths[c] = std::max(widths[c], Width(row[c]));
  }
  std::string text;
  const auto append_line = [&](const std::vector<std::string>& cells) {
    std::string line;
    for (std::size_t c = 0; c < columns; ++c) {
      const std::string pad(widths[c] - Width(cells[c]), ' ');
      if (c) line += "  ";
      line += align[c] == Align::kRight ? pad + cells[c] : cells[c] + pad;
    }
    line.erase(line.find_last_not_of(' ') + 1);
    text += line + '\n';
  };
  append_line(header);
  for (const auto& row : rows) append_line(row);
  return text;
}

}  // namespace boptgmm::report_text
