#pragma once
// For the adapter's tests: the connection behind a store this adapter opened,
// so that they can check the settings the open promises (journal mode,
// synchronous, busy timeout, foreign keys, query_only) on the store itself.

#include "boptgmm/application/ports/trial_store.h"
#include "connection.h"

namespace boptgmm::sqlite {

/// @throws std::bad_cast unless `store` came from OpenSqliteTrialStore or
///         OpenSqliteTrialStoreReader.
Connection& StoreConnection(TrialStoreReader& store);

}  // namespace boptgmm::sqlite
