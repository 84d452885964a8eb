#pragma once
// Reads a CSV of numbers exactly (std::from_chars), for tests that compare
// written values bit for bit.

#include <charconv>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include <Eigen/Core>
#include <catch2/catch.hpp>

namespace boptgmm::testing {

/// The rows after the header line (returned in *header) as a matrix. Every
/// field must be a whole number and every row as wide as the first.
inline Eigen::MatrixXd ParseNumericCsv(const std::string& text, std::string* header) {
  std::istringstream in(text);
  std::getline(in, *header);
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = line.find(',', start);
      const std::string field = line.substr(start, comma - start);
      double value = 0.0;
      const auto [ptr, ec] = std::from_chars(field.data(), field.data() + field.size(), value);
      REQUIRE(ec == std::errc());
      REQUIRE(ptr == field.data() + field.size());
      row.push_back(value);
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    if (!rows.empty()) REQUIRE(row.size() == rows.front().size());
    rows.push_back(row);
  }
  Eigen::MatrixXd table(static_cast<Eigen::Index>(rows.size()),
                        rows.empty() ? 0 : static_cast<Eigen::Index>(rows[0].size()));
  for (std::size_t r = 0; r < rows.size(); ++r) {
    for (std::size_t c = 0; c < rows[r].size(); ++c) {
      table(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = rows[r][c];
    }
  }
  return table;
}

}  // namespace boptgmm::testing
