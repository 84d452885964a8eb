#pragma once
/// @file
/// The TrialStore kept in one SQLite database file (schema and durability:
/// docs/file-formats.md). Each mutating call is one committed transaction;
/// run locks are kernel locks that die with their process.

#include <chrono>
#include <filesystem>
#include <memory>

#include "boptgmm/application/ports/trial_store.h"

namespace boptgmm {

/// Where the database is and how to open it.
struct SqliteTrialStoreOptions {
  /// The database file. Its directory must be writable for kReadWrite (SQLite
  /// keeps `<path>-wal` and `<path>-shm` beside it; run locks use `<path>.locks`).
  std::filesystem::path path;

  enum class Access {
    /// Read and write; creates the file when missing.
    kReadWrite,
    /// For reports and listings: never creates or modifies the database or
    /// its lock file. Mutating calls and LockRun throw TrialStoreError kReadOnly.
    kReadOnly,
  };
  Access access = Access::kReadWrite;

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
};

/// Opens (kReadWrite: creates or upgrades) the database and checks it before
/// returning: that it is a bopt-gmm database, passes SQLite's quick check,
/// has a schema this build reads, and (kReadWrite) can be written.
/// @throws InvalidArgument for an empty path or a negative busy_timeout.
/// @throws TrialStoreError kCorrupt, kNewerSchema, kReadOnly, kBusy, kFull,
///         kIo, or kNotFound for a missing file in kReadOnly — all before
///         anything is modified: a file refused here is left byte-for-byte as it was.
std::unique_ptr<TrialStore> OpenSqliteTrialStore(const SqliteTrialStoreOptions& options);

}  // namespace boptgmm
