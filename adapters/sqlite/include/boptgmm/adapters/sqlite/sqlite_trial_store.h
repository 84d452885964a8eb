#pragma once
/// @file
/// The TrialStore kept in one SQLite database file (schema and durability:
/// docs/file-formats.md). Each mutating call is one committed transaction;
/// run locks are kernel locks that die with their process. Reports open it
/// with OpenSqliteTrialStoreReader, which can only read.

#include <chrono>
#include <filesystem>
#include <memory>

#include "boptgmm/application/ports/run_events.h"
#include "boptgmm/application/ports/trial_store.h"

namespace boptgmm {

/// Where the database is and how to open it.
struct SqliteTrialStoreOptions {
  /// The database file. Its directory must be writable for kReadWrite (SQLite
  /// keeps `<path>-wal` and `<path>-shm` beside it; run locks use `<path>.locks`).
  std::filesystem::path path;

  enum class Access {
    /// Read and write; creates the file when missing (see `create`).
    kReadWrite,
    /// Never creates or modifies the database or its lock file; mutating
    /// calls and LockRun throw TrialStoreError kReadOnly. Reports should use
    /// OpenSqliteTrialStoreReader, whose interface has no writes at all.
    kReadOnly,
  };
  Access access = Access::kReadWrite;

  /// kReadWrite only: whether a missing file, or an existing empty (0-byte)
  /// one, becomes a new database. An empty file is treated as a new
  /// database on purpose: it holds nothing to lose, and `touch runs.db`
  /// then works as users expect. With false (`resume`, which never
  /// creates) both are refused with kNotFound and an empty file is left
  /// byte-for-byte unchanged.
  bool create = true;

  /// How long a call waits for another connection's write transaction before
  /// throwing TrialStoreError kBusy. Must be >= 0.
  std::chrono::milliseconds busy_timeout{5000};

  enum class Synchronous {
    /// Every commit is on disk when the call returns, power loss included.
    kFull,
    /// Commits survive a crash of the process but the last ones may be lost
    /// on power loss (the database stays consistent). Faster.
    kNormal,
  };
  Synchronous synchronous = Synchronous::kFull;

  /// kReadWrite: the clock that stamps updated_utc (SetRunStatus), the lock
  /// holder's since_utc and schema_version.applied_utc; the store never
  /// reads the system time itself. Required for kReadWrite (must outlive
  /// the store); unused for kReadOnly.
  const Clock* clock = nullptr;
};

/// Opens (kReadWrite: creates or upgrades) the database and checks it before
/// returning: that it is a bopt-gmm database, passes SQLite's quick check,
/// has a schema this build reads, and (kReadWrite) can be written.
/// @throws InvalidArgument for an empty path, a negative busy_timeout or,
///         for kReadWrite, no clock.
/// @throws TrialStoreError kCorrupt (also for a file whose size is not a
///         whole number of its pages: cut short), kNewerSchema, kReadOnly,
///         kBusy (another connection holds the write lock), kFull, kIo, or
///         kNotFound for a missing file in kReadOnly or with create = false —
///         all before anything is modified: a file refused here is left
///         byte-for-byte as it was.
std::unique_ptr<TrialStore> OpenSqliteTrialStore(const SqliteTrialStoreOptions& options);

/// Opens the database at `path` for reading only (as Access::kReadOnly), for
/// `runs`, `report`, `export` and `evaluate --run`: it never creates or
/// modifies the database or its lock file, and takes no run lock.
/// @throws InvalidArgument for an empty path or a negative busy_timeout.
/// @throws TrialStoreError as OpenSqliteTrialStore, kNotFound for a missing file.
std::unique_ptr<TrialStoreReader> OpenSqliteTrialStoreReader(
    const std::filesystem::path& path,
    std::chrono::milliseconds busy_timeout = std::chrono::milliseconds(5000));

}  // namespace boptgmm
