#include "open_database.h"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <string>
#include <system_error>

#include "file_header.h"
#include "schema.h"
#include "uri.h"

namespace boptgmm::sqlite {
namespace {

namespace fs = std::filesystem;
using Kind = TrialStoreError::Kind;
using Access = SqliteTrialStoreOptions::Access;

std::string Hex(std::uint32_t value) {
  std::array<char, 16> text{};
  std::snprintf(text.data(), text.size(), "0x%08X", value);
  return text.data();
}

[[noreturn]] void ThrowNewerSchema(const fs::path& path, std::int64_t version) {
  ThrowStoreError(Kind::kNewerSchema, path,
                  "written by a newer bopt-gmm (schema " + std::to_string(version) +
                      ", this build reads <= " + std::to_string(CurrentSchemaVersion()) + ")");
}

[[noreturn]] void ThrowNothingToOpen(const fs::path& path, const std::string& what) {
  ThrowStoreError(Kind::kNotFound, path,
                  what + ": no bopt-gmm database here, and this open never creates one (nothing "
                         "was changed); check the path");
}

void CheckOwner(const fs::path& path, std::uint32_t application_id, std::int64_t version,
                std::int64_t objects) {
  const auto ours = static_cast<std::uint32_t>(kApplicationId);
  if (application_id == ours) return;
  if (application_id == 0 && version == 0 && objects == 0) return;  // empty: ours to fill
  ThrowStoreError(Kind::kCorrupt, path,
                  "is not a bopt-gmm database (SQLite application_id " + Hex(application_id) +
                      ", bopt-gmm uses " + Hex(ours) +
                      (objects > 0 && application_id == 0
                           ? ", and it holds another program's tables)"
                           : ")"));
}

bool Writable(const fs::path& path, int mode) {
  return ::faccessat(AT_FDCWD, path.c_str(), mode, AT_EACCESS) == 0;
}

// 1. Outside SQLite: existence, size, permissions and the header. Returns
// whether the file exists.
bool CheckFile(const SqliteTrialStoreOptions& options, const fs::path& directory) {
  const fs::path& path = options.path;
  const bool read_only = options.access == Access::kReadOnly;
  std::error_code error;
  const fs::file_status status = fs::status(path, error);
  const bool exists = fs::exists(status);
  if (exists && !fs::is_regular_file(status)) {
    ThrowStoreError(Kind::kIo, path, "is not a regular file");
  }
  if (!exists) {
    if (read_only) ThrowNothingToOpen(path, "no such file (a read-only open)");
    if (!options.create) ThrowNothingToOpen(path, "no such file");
    if (!fs::is_directory(directory, error)) {
      ThrowStoreError(Kind::kIo, path, "its directory " + directory.string() + " does not exist");
    }
  } else {
    const FileHeader header = ReadFileHeader(path);
    if (header.empty && !read_only && !options.create) {
      ThrowNothingToOpen(path, "the file is empty (0 bytes)");
    }
    if (!header.empty) {
      CheckOwner(path, header.application_id, header.user_version, /*objects=*/0);
      if (header.user_version > static_cast<std::uint32_t>(CurrentSchemaVersion())) {
        ThrowNewerSchema(path, header.user_version);
      }
    }
  }
  if (!read_only) {
    if (exists && !Writable(path, W_OK)) {
      ThrowStoreError(Kind::kReadOnly, path, "the file is not writable");
    }
    if (!Writable(directory, W_OK | X_OK)) {
      ThrowStoreError(Kind::kReadOnly, path,
                      "its directory " + directory.string() +
                          " is not writable (SQLite keeps its -wal and -shm files there, "
                          "bopt-gmm its .locks file)");
    }
  }
  return exists;
}

// 2. Opens the connection and reads the application id, the first read.
// A WAL-mode database in a directory a reader cannot write needs the
// immutable flag, which is only safe when no writer can be at work: a writer
// would have had to create "<path>-wal" there.
std::unique_ptr<Connection> Connect(const SqliteTrialStoreOptions& options, bool exists,
                                    const fs::path& directory) {
  const fs::path& path = options.path;
  const bool read_only = options.access == Access::kReadOnly;
  const int flags = (read_only ? SQLITE_OPEN_READONLY
                               : SQLITE_OPEN_READWRITE | (exists ? 0 : SQLITE_OPEN_CREATE)) |
                    SQLITE_OPEN_NOMUTEX;
  auto connection = std::make_unique<Connection>(path, flags, "");
  // No checkpoint at close until the checks pass: closing must not write
  // into a file we are about to refuse.
  sqlite3_db_config(connection->handle(), SQLITE_DBCONFIG_NO_CKPT_ON_CLOSE, 1, nullptr);
  connection->SetBusyTimeout(options.busy_timeout);
  try {
    connection->QueryInt("PRAGMA application_id", "reading the application id");
    return connection;
  } catch (const TrialStoreError& e) {
    std::error_code error;
    if (!read_only || Writable(directory, W_OK | X_OK)) throw;
    if (fs::exists(path.string() + "-wal", error)) {
      // SQLite's own message ("unable to open database file", errno ENOENT)
      // names neither the directory nor the cause.
      ThrowStoreError(Kind::kReadOnly, path,
                      "its directory " + directory.string() + " is not writable and " +
                          path.filename().string() +
                          "-wal exists: reading a database whose write-ahead log may hold data "
                          "needs SQLite's -shm index file beside it, which it cannot create or "
                          "use there; make the directory writable, or let a writer finish so "
                          "that it folds the log back (SQLite said: " + e.what() + ")");
    }
  }
  connection.reset();
  connection = std::make_unique<Connection>(
      path, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX | SQLITE_OPEN_URI,
      FileUri(path, "immutable=1"));
  connection->SetBusyTimeout(options.busy_timeout);
  connection->QueryInt("PRAGMA application_id", "reading the application id");
  return connection;
}

}  // namespace

std::unique_ptr<Connection> OpenDatabase(const SqliteTrialStoreOptions& options) {
  const fs::path& path = options.path;
  const bool read_only = options.access == Access::kReadOnly;
  const fs::path directory = path.has_parent_path() ? path.parent_path() : fs::path(".");
  const bool exists = CheckFile(options, directory);
  std::unique_ptr<Connection> connection = Connect(options, exists, directory);

  // 3. The same checks through SQLite (which sees a newer header in the WAL),
  // in one read transaction: another process may be creating the schema right
  // now, and separate reads could see its id before and its tables after.
  connection->Exec("BEGIN", "reading the header");
  const std::int64_t objects =
      connection->QueryInt("SELECT count(*) FROM sqlite_schema", "reading the schema");
  const std::int64_t version =
      connection->QueryInt("PRAGMA user_version", "reading the schema version");
  const std::int64_t application_id =
      connection->QueryInt("PRAGMA application_id", "reading the application id");
  connection->Exec("COMMIT", "reading the header");
  CheckOwner(path, static_cast<std::uint32_t>(application_id), version, objects);
  if (version > CurrentSchemaVersion()) ThrowNewerSchema(path, version);
  {
    Statement check(*connection, "PRAGMA quick_check");
    std::string verdict;
    if (check.Step("checking the database")) verdict = check.Text(0);
    if (verdict != "ok") {
      ThrowStoreError(Kind::kCorrupt, path, "fails SQLite's integrity check: " + verdict);
    }
  }
  if (version == 0 && (read_only || !options.create)) {
    ThrowNothingToOpen(path, "an SQLite file without bopt-gmm's tables (nothing was stored yet)");
  }

  if (read_only) {
    // Every older schema reads as it is (a table a later version added
    // reads as empty: schema 1 has no aborted episodes).
    connection->Exec("PRAGMA query_only = ON", "opening read-only");
    return connection;
  }

  // 4. A write probe that changes nothing: SQLite silently opens a file it
  // may not write read-only, and another writer may hold the lock.
  if (sqlite3_db_readonly(connection->handle(), "main") == 1) {
    ThrowStoreError(Kind::kReadOnly, path, "SQLite can only open it read-only");
  }
  connection->BeginWrite("checking that the database can be written");
  connection->Exec("ROLLBACK", "checking that the database can be written");

  // 5. Only now change the file: WAL, durability, schema.
  connection->SwitchToWal();
  connection->Exec(options.synchronous == SqliteTrialStoreOptions::Synchronous::kFull
                       ? "PRAGMA synchronous = FULL"
                       : "PRAGMA synchronous = NORMAL",
                   "setting the synchronous mode");
  connection->Exec("PRAGMA foreign_keys = ON", "enabling foreign keys");
  Migrate(*connection, static_cast<int>(version), Migrations(), options.clock->UtcTimestamp());
  sqlite3_db_config(connection->handle(), SQLITE_DBCONFIG_NO_CKPT_ON_CLOSE, 0, nullptr);
  return connection;
}

}  // namespace boptgmm::sqlite
