#pragma once
// A thin RAII layer over one sqlite3 connection: statements, transactions, and
// the translation of SQLite result codes into TrialStoreError kinds with
// messages that name the database and say what to do.

#include <sqlite3.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>

#include "boptgmm/application/ports/trial_store.h"
#include "codec.h"

namespace boptgmm::sqlite {

/// The TrialStoreError kind for an SQLite result code.
TrialStoreError::Kind KindOfResult(int code);

/// What the user can do about an error of `kind` (one clause, no full stop).
std::string AdviceFor(TrialStoreError::Kind kind);

/// Throws TrialStoreError(kind, "<path>: <detail>; <advice>").
[[noreturn]] void ThrowStoreError(TrialStoreError::Kind kind, const std::filesystem::path& path,
                                  const std::string& detail);

class Connection;

/// One prepared statement. Bind indices start at 1, columns at 0.
/// Movable, not copyable.
class Statement {
 public:
  Statement(Connection& connection, const char* sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  Statement(Statement&& other) noexcept
      : connection_(other.connection_), statement_(std::exchange(other.statement_, nullptr)) {}
  Statement& operator=(Statement&&) = delete;

  Statement& Bind(int index, std::int64_t value);
  Statement& Bind(int index, int value) { return Bind(index, static_cast<std::int64_t>(value)); }
  Statement& Bind(int index, const std::string& value);
  Statement& Bind(int index, const Bytes& value);
  /// NaN is stored as NULL: SQLite would turn it into NULL anyway, and
  /// ExactDouble reads NULL back as the quiet NaN.
  Statement& BindDouble(int index, double value);
  Statement& BindNull(int index);

  /// Steps once: true with a row ready, false when done.
  /// @throws TrialStoreError (the mapped kind) with `context` in the message.
  bool Step(const std::string& context);
  /// Steps to the end (for INSERT/UPDATE) and resets for reuse.
  void Run(const std::string& context);

  int ColumnType(int column) const { return sqlite3_column_type(statement_, column); }
  std::int64_t Int(int column) const { return sqlite3_column_int64(statement_, column); }
  std::string Text(int column) const;
  /// Pointer and size of a BLOB column (pointer may be null when empty).
  std::pair<const unsigned char*, std::size_t> Blob(int column) const;
  double Double(int column) const { return sqlite3_column_double(statement_, column); }

 private:
  Connection& connection_;
  sqlite3_stmt* statement_ = nullptr;
};

/// One open database connection. Not copyable or movable.
class Connection {
 public:
  /// Opens `path` with sqlite3_open_v2 `flags`; `uri` replaces the path when
  /// not empty (for immutable read-only opens).
  /// @throws TrialStoreError when SQLite cannot open it.
  Connection(std::filesystem::path path, int flags, const std::string& uri = "");
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  Connection(Connection&&) = delete;
  Connection& operator=(Connection&&) = delete;

  const std::filesystem::path& path() const { return path_; }
  sqlite3* handle() { return db_; }

  void SetBusyTimeout(std::chrono::milliseconds timeout);

  /// Runs SQL without results. @throws TrialStoreError on failure.
  void Exec(const std::string& sql, const std::string& context);
  /// The single value of a one-row, one-column query as int64.
  std::int64_t QueryInt(const char* sql, const std::string& context);

  /// Throws the TrialStoreError for result `code`, naming `context` and
  /// SQLite's own message.
  [[noreturn]] void Fail(int code, const std::string& context) const;

  /// Starts a write transaction (BEGIN IMMEDIATE), waiting up to the busy
  /// timeout for another connection's write lock, then throwing kBusy with
  /// the cause. Once a wait has run out, later calls try once without
  /// waiting until one succeeds: a connection that holds the lock that long
  /// is not a bopt-gmm writer finishing a commit but a program keeping a
  /// transaction open, and a process that is failing because of it must
  /// not wait again for every write on its way out.
  void BeginWrite(const std::string& context);

  /// Switches the database to WAL (`PRAGMA journal_mode = WAL`), retrying
  /// within the busy timeout: SQLite answers busy at once (without its busy
  /// handler) while another process creating the same file reads it.
  /// @throws TrialStoreError kIo when SQLite cannot use WAL for this file.
  void SwitchToWal();

  /// Runs `body` inside BEGIN IMMEDIATE … COMMIT; rolls back and rethrows
  /// when anything throws, so a failed call leaves the database unchanged.
  template <typename Body>
  void Write(const std::string& context, Body&& body) {
    BeginWrite(context);
    try {
      body();
      Exec("COMMIT", context);
    } catch (...) {
      RollbackIfOpen();
      throw;
    }
  }

  /// Runs `body` inside one read transaction (a consistent snapshot).
  template <typename Body>
  auto Read(const std::string& context, Body&& body) {
    Exec("BEGIN", context);
    try {
      auto result = body();
      Exec("COMMIT", context);
      return result;
    } catch (...) {
      RollbackIfOpen();
      throw;
    }
  }

 private:
  void RollbackIfOpen() noexcept;

  std::filesystem::path path_;
  sqlite3* db_ = nullptr;
  std::chrono::milliseconds busy_timeout_{0};
  // A write lock wait ran out and no write has succeeded since.
  bool blocked_ = false;
};

}  // namespace boptgmm::sqlite
