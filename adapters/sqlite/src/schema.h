#pragma once
// The database schema and its migrations. Version N is reached from N-1 by
// step N-1 of the list; version 0 is an empty file. The version lives in
// PRAGMA user_version, the file's owner in PRAGMA application_id.

#include <cstdint>
#include <span>
#include <string>

#include "connection.h"

namespace boptgmm::sqlite {

/// "BGMM": marks the file as a bopt-gmm trial store.
inline constexpr std::int32_t kApplicationId = 0x42474D4D;

/// One schema step, from version `index` to `index + 1`.
struct Migration {
  /// What the step does, for error messages.
  const char* description;
  /// The SQL statements of the step.
  const char* sql;
};

/// The steps of this build; its schema version is their count.
std::span<const Migration> Migrations();
/// Migrations().size().
int CurrentSchemaVersion();

/// Brings the database from `from_version` to `steps.size()` in one
/// BEGIN IMMEDIATE transaction and records the version and application id
/// with it: after a failure (kFull, kBusy, a bad step) nothing has changed.
/// `applied_utc` (the store's clock's time) stamps each step's
/// schema_version row. Precondition: 0 <= from_version <= steps.size().
void Migrate(Connection& connection, int from_version, std::span<const Migration> steps,
             const std::string& applied_utc);

}  // namespace boptgmm::sqlite
