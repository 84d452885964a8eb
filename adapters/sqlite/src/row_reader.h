#pragma once
// Reads the columns of one result row, turning anything that does not decode
// into TrialStoreError kCorrupt naming the database, the table, the row and
// the column.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>

#include <Eigen/Core>

#include "boptgmm/application/ports/trial_store.h"
#include "boptgmm/domain/errors.h"
#include "connection.h"

namespace boptgmm::sqlite {

/// Borrows the statement and the path; lives no longer than the row.
class RowReader {
 public:
  /// `row` names the row in messages, e.g. "table trials, run 'x' trial 3".
  RowReader(const Statement& statement, const std::filesystem::path& path, std::string row)
      : statement_(statement), path_(path), row_(std::move(row)) {}

  [[noreturn]] void Corrupt(const std::string& detail) const;

  std::int64_t Int(int column, const char* name) const;
  /// An integer that fits an int.
  int Int32(int column, const char* name) const;
  std::string Text(int column, const char* name) const;
  /// A number stored bit-exactly; NULL reads as NaN (the one value SQLite
  /// cannot store as REAL).
  double ExactDouble(int column, const char* name) const;
  /// Pointer and size of a BLOB (NULL too when `nullable`).
  std::pair<const unsigned char*, std::size_t> Blob(int column, const char* name,
                                                    bool nullable = false) const;
  /// A blob of 8-byte little-endian doubles.
  Eigen::VectorXd Vector(int column, const char* name) const;
  /// A seed stored as decimal text.
  std::uint64_t Seed(int column) const;
  /// A status stored as text, through `parse` (which throws InvalidArgument
  /// for unknown text).
  template <typename Enum, typename Parse>
  Enum Status(int column, const char* name, Parse parse) const {
    const std::string text = Text(column, name);
    try {
      return parse(text);
    } catch (const InvalidArgument& e) {
      Corrupt(e.what());
    }
  }

 private:
  const Statement& statement_;
  const std::filesystem::path& path_;
  std::string row_;
};

}  // namespace boptgmm::sqlite
