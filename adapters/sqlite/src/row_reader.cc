#include "row_reader.h"

#include <climits>
#include <limits>
#include <optional>

#include "codec.h"

namespace boptgmm::sqlite {

void RowReader::Corrupt(const std::string& detail) const {
  ThrowStoreError(TrialStoreError::Kind::kCorrupt, path_, row_ + ": " + detail);
}

std::int64_t RowReader::Int(int column, const char* name) const {
  if (statement_.ColumnType(column) != SQLITE_INTEGER) {
    Corrupt(std::string(name) + " is not an integer");
  }
  return statement_.Int(column);
}

int RowReader::Int32(int column, const char* name) const {
  const std::int64_t value = Int(column, name);
  if (value < INT_MIN || value > INT_MAX) {
    Corrupt(std::string(name) + " = " + std::to_string(value) + " is out of range");
  }
  return static_cast<int>(value);
}

std::string RowReader::Text(int column, const char* name) const {
  if (statement_.ColumnType(column) != SQLITE_TEXT) Corrupt(std::string(name) + " is not text");
  return statement_.Text(column);
}

double RowReader::ExactDouble(int column, const char* name) const {
  switch (statement_.ColumnType(column)) {
    case SQLITE_NULL:
      return std::numeric_limits<double>::quiet_NaN();
    case SQLITE_FLOAT:
      return statement_.Double(column);
    case SQLITE_INTEGER:
      return static_cast<double>(statement_.Int(column));
    default:
      Corrupt(std::string(name) + " is not a number");
  }
}

std::pair<const unsigned char*, std::size_t> RowReader::Blob(int column, const char* name,
                                                             bool nullable) const {
  const int type = statement_.ColumnType(column);
  if (!(type == SQLITE_BLOB || (nullable && type == SQLITE_NULL))) {
    Corrupt(std::string(name) + " is not a blob");
  }
  return statement_.Blob(column);
}

Eigen::VectorXd RowReader::Vector(int column, const char* name) const {
  const auto [data, size] = Blob(column, name);
  std::optional<Eigen::VectorXd> v = DecodeVector(data, size);
  if (!v) {
    Corrupt(std::string(name) + " has " + std::to_string(size) + " bytes, not a multiple of 8");
  }
  return *v;
}

std::uint64_t RowReader::Seed(int column) const {
  const std::string text = Text(column, "seed");
  const std::optional<std::uint64_t> seed = SeedFromText(text);
  if (!seed) Corrupt("seed '" + text + "' is not a decimal number in [0, 2^64)");
  return *seed;
}

}  // namespace boptgmm::sqlite
