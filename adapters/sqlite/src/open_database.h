#pragma once
// The open sequence of the SQLite trial store: check the file outside SQLite,
// open it, check it again through SQLite, and only then (read-write) switch
// it to WAL, set durability and migrate the schema. A file refused at any
// step is left byte-for-byte as it was.

#include <memory>

#include "boptgmm/adapters/sqlite/sqlite_trial_store.h"
#include "connection.h"

namespace boptgmm::sqlite {

/// Opens `options.path` as options.access says. Preconditions (checked by
/// the factories): a non-empty path, busy_timeout in [0, INT_MAX], and a
/// clock for kReadWrite.
/// @throws TrialStoreError as documented at OpenSqliteTrialStore.
std::unique_ptr<Connection> OpenDatabase(const SqliteTrialStoreOptions& options);

}  // namespace boptgmm::sqlite
