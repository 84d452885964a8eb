#include "connection.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <string>
#include <thread>

namespace boptgmm::sqlite {

TrialStoreError::Kind KindOfResult(int code) {
  using Kind = TrialStoreError::Kind;
  if (code == SQLITE_CONSTRAINT_PRIMARYKEY || code == SQLITE_CONSTRAINT_UNIQUE) {
    return Kind::kExists;
  }
  if (code == SQLITE_CONSTRAINT_FOREIGNKEY) return Kind::kNotFound;
  switch (code & 0xff) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      return Kind::kBusy;
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
    case SQLITE_FORMAT:
    case SQLITE_SCHEMA:
      return Kind::kCorrupt;
    case SQLITE_READONLY:
    case SQLITE_PERM:
      return Kind::kReadOnly;
    case SQLITE_FULL:
      return Kind::kFull;
    default:
      return Kind::kIo;
  }
}

std::string AdviceFor(TrialStoreError::Kind kind) {
  using Kind = TrialStoreError::Kind;
  switch (kind) {
    case Kind::kBusy:
      return "another process keeps the database busy; wait for it to finish or stop it, then "
             "retry";
    case Kind::kCorrupt:
      return "restore the file from a backup or use a new database file";
    case Kind::kNewerSchema:
      return "use the bopt-gmm that wrote it, or a newer one";
    case Kind::kReadOnly:
      return "make the file and its directory writable, or open the store read-only";
    case Kind::kFull:
      return "free disk space (or quota), then resume the run; nothing of the failed call was "
             "stored";
    case Kind::kLocked:
      return "wait for that process to finish or stop it; a crashed process releases its lock "
             "by itself";
    case Kind::kNotFound:
      return "list the runs to see what the database holds";
    case Kind::kExists:
      return "load the run's history and continue after what is stored";
    case Kind::kIo:
      return "check the disk, the path and the permissions, then retry";
  }
  return "retry";
}

void ThrowStoreError(TrialStoreError::Kind kind, const std::filesystem::path& path,
                     const std::string& detail) {
  throw TrialStoreError(kind, path.string() + ": " + detail + "; " + AdviceFor(kind));
}

Statement::Statement(Connection& connection, const char* sql) : connection_(connection) {
  const int rc = sqlite3_prepare_v2(connection_.handle(), sql, -1, &statement_, nullptr);
  if (rc != SQLITE_OK) connection_.Fail(rc, "preparing \"" + std::string(sql) + "\"");
}

Statement::~Statement() { sqlite3_finalize(statement_); }

Statement& Statement::Bind(int index, std::int64_t value) {
  sqlite3_bind_int64(statement_, index, value);
  return *this;
}

Statement& Statement::Bind(int index, const std::string& value) {
  sqlite3_bind_text(statement_, index, value.data(), static_cast<int>(value.size()),
                    SQLITE_TRANSIENT);
  return *this;
}

Statement& Statement::Bind(int index, const Bytes& value) {
  // An empty vector has no data pointer; zeroblob(0) keeps it a BLOB, not NULL.
  if (value.empty()) {
    sqlite3_bind_zeroblob(statement_, index, 0);
  } else {
    sqlite3_bind_blob(statement_, index, value.data(), static_cast<int>(value.size()),
                      SQLITE_TRANSIENT);
  }
  return *this;
}

Statement& Statement::BindDouble(int index, double value) {
  if (std::isnan(value)) return BindNull(index);
  sqlite3_bind_double(statement_, index, value);
  return *this;
}

Statement& Statement::BindNull(int index) {
  sqlite3_bind_null(statement_, index);
  return *this;
}

bool Statement::Step(const std::string& context) {
  const int rc = sqlite3_step(statement_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  connection_.Fail(rc, context);
}

void Statement::Run(const std::string& context) {
  while (Step(context)) {
  }
  // Ready to be bound and run again.
  sqlite3_reset(statement_);
}

std::string Statement::Text(int column) const {
  const auto* text = sqlite3_column_text(statement_, column);
  const int size = sqlite3_column_bytes(statement_, column);
  return text == nullptr ? std::string() : std::string(reinterpret_cast<const char*>(text), size);
}

std::pair<const unsigned char*, std::size_t> Statement::Blob(int column) const {
  const auto* data = static_cast<const unsigned char*>(sqlite3_column_blob(statement_, column));
  const int size = sqlite3_column_bytes(statement_, column);
  return {data, static_cast<std::size_t>(size)};
}

Connection::Connection(std::filesystem::path path, int flags, const std::string& uri)
    : path_(std::move(path)) {
  const std::string name = uri.empty() ? path_.string() : uri;
  const int rc = sqlite3_open_v2(name.c_str(), &db_, flags, nullptr);
  if (rc != SQLITE_OK) {
    const std::string message = db_ != nullptr ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
    sqlite3_close(db_);
    db_ = nullptr;
    ThrowStoreError(KindOfResult(rc), path_, "cannot open the database: " + message);
  }
  sqlite3_extended_result_codes(db_, 1);
}

Connection::~Connection() { sqlite3_close(db_); }

void Connection::SetBusyTimeout(std::chrono::milliseconds timeout) {
  busy_timeout_ = timeout;
  sqlite3_busy_timeout(db_, static_cast<int>(timeout.count()));
}

void Connection::BeginWrite(const std::string& context) {
  if (blocked_) sqlite3_busy_timeout(db_, 0);
  const int rc = sqlite3_exec(db_, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr);
  if (blocked_) sqlite3_busy_timeout(db_, static_cast<int>(busy_timeout_.count()));
  if (rc == SQLITE_OK) {
    blocked_ = false;
    return;
  }
  if ((rc & 0xff) != SQLITE_BUSY) Fail(rc, context);
  const std::string waited =
      blocked_ ? "still held (this store gave up waiting for it earlier)"
               : "held for more than the " + std::to_string(busy_timeout_.count()) +
                     " ms this store waits";
  blocked_ = true;
  ThrowStoreError(TrialStoreError::Kind::kBusy, path_,
                  context + ": another connection holds the database's write lock, " + waited +
                      ". bopt-gmm's own writers hold it for milliseconds per commit, so it is "
                      "most likely another program keeping a transaction open (e.g. an sqlite3 "
                      "shell after BEGIN); nothing of this call was stored");
}

void Connection::SwitchToWal() {
  std::string mode;
  const auto deadline = std::chrono::steady_clock::now() + busy_timeout_;
  for (;;) {
    try {
      Statement journal(*this, "PRAGMA journal_mode = WAL");
      if (journal.Step("switching to WAL")) mode = journal.Text(0);
      break;
    } catch (const TrialStoreError& e) {
      if (e.kind() != TrialStoreError::Kind::kBusy || std::chrono::steady_clock::now() >= deadline) {
        throw;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  if (mode != "wal") {
    ThrowStoreError(TrialStoreError::Kind::kIo, path_,
                    "SQLite cannot use write-ahead logging here (journal mode '" + mode +
                        "'); keep the database on a local disk, not a network file system");
  }
}

void Connection::Exec(const std::string& sql, const std::string& context) {
  const int rc = sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, nullptr);
  if (rc != SQLITE_OK) Fail(rc, context);
}

std::int64_t Connection::QueryInt(const char* sql, const std::string& context) {
  Statement statement(*this, sql);
  if (!statement.Step(context)) Fail(SQLITE_CORRUPT, context + ": no result");
  return statement.Int(0);
}

void Connection::Fail(int code, const std::string& context) const {
  TrialStoreError::Kind kind = KindOfResult(code);
  const int error = db_ != nullptr ? sqlite3_system_errno(db_) : 0;
  // SQLite says SQLITE_FULL only for ENOSPC and short writes; a quota or a
  // file-size limit surfaces as an I/O error carrying the errno.
  if (kind == TrialStoreError::Kind::kIo &&
      (error == ENOSPC || error == EDQUOT || error == EFBIG)) {
    kind = TrialStoreError::Kind::kFull;
  }
  std::string detail = context + ": " + sqlite3_errstr(code);
  if ((kind == TrialStoreError::Kind::kIo || kind == TrialStoreError::Kind::kFull) && error != 0) {
    detail += " (SQLite code " + std::to_string(code) + ", " + std::strerror(error) + ")";
  }
  const char* message = db_ != nullptr ? sqlite3_errmsg(db_) : nullptr;
  if (message != nullptr && detail.find(message) == std::string::npos &&
      std::string(message) != "not an error") {
    detail += " (" + std::string(message) + ")";
  }
  if (kind == TrialStoreError::Kind::kBusy) {
    detail += " after waiting " + std::to_string(busy_timeout_.count()) + " ms";
  }
  ThrowStoreError(kind, path_, detail);
}

void Connection::RollbackIfOpen() noexcept {
  if (db_ != nullptr && sqlite3_get_autocommit(db_) == 0) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
}

}  // namespace boptgmm::sqlite
