#pragma once
// Number and text helpers shared by the report renderings. Everything is
// locale-independent (std::to_chars), so a report reads the same everywhere.

#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "boptgmm/application/report_runs.h"

namespace boptgmm::report_text {

/// The shortest text that reads back to the same double ("nan", "inf" when
/// not finite).
std::string Exact(double value);

/// `value` with `decimals` digits after the point, e.g. Fixed(2.5, 2) = "2.50".
std::string Fixed(double value, int decimals);

/// A rate in [0, 1] as a percentage with one decimal: "62.0 %".
std::string Percent(double rate);

/// "62.0 % [48.1, 74.1]": a rate and its interval in percent.
std::string PercentWithInterval(const SuccessEstimate& success);

/// The entries of `values` as Exact() texts joined by single spaces.
std::string JoinExact(const Eigen::VectorXd& values);

/// One CSV field, quoted when RFC 4180 requires it.
std::string CsvField(std::string_view field);

/// Fields joined by commas, ended by "\n".
std::string CsvRow(const std::vector<std::string>& fields);

/// How a table column lines up.
enum class Align { kLeft, kRight };

/// Rows under a header, each column padded to its widest cell (counted in
/// UTF-8 code points) and separated by two spaces; no trailing blanks.
std::string AlignedTable(const std::vector<std::string>& header,
                         const std::vector<Align>& align,
                         const std::vector<std::vector<std::string>>& rows);

}  // namespace boptgmm::report_text
