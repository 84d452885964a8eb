#include "schema.h"

#include <algorithm>
#include <string>

namespace boptgmm::sqlite {
namespace {

// Columns holding doubles that must read back bit-exactly are declared
// without a type: a REAL column lets SQLite store integral values as
// integers, which turns -0.0 into 0. NULL stands for NaN (SQLite stores NaN
// as NULL whatever one does). Seeds are decimal TEXT because INTEGER is
// signed 64-bit and a seed >= 2^63 would show negative in every tool.
constexpr const char* kSchemaV1 = R"sql(
CREATE TABLE runs (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  name TEXT NOT NULL UNIQUE,
  seed TEXT NOT NULL,
  kind TEXT NOT NULL,
  software_version TEXT NOT NULL,
  created_utc TEXT NOT NULL,
  updated_utc TEXT NOT NULL,
  status TEXT NOT NULL CHECK (status IN ('running', 'interrupted', 'finished')),
  status_message TEXT NOT NULL,
  wall_seconds NOT NULL CHECK (typeof(wall_seconds) IN ('real', 'integer')),
  policy_components INTEGER NOT NULL,
  policy_state_dim INTEGER NOT NULL,
  policy BLOB NOT NULL
);
CREATE TABLE run_config (
  run INTEGER NOT NULL REFERENCES runs(id),
  position INTEGER NOT NULL,
  key TEXT NOT NULL,
  value TEXT NOT NULL,
  PRIMARY KEY (run, position),
  UNIQUE (run, key)
);
CREATE TABLE trials (
  run INTEGER NOT NULL REFERENCES runs(id),
  number INTEGER NOT NULL CHECK (number >= 0),
  update_vector BLOB NOT NULL,
  status TEXT NOT NULL CHECK (status IN ('pending', 'complete', 'invalid')),
  episodes INTEGER NOT NULL,
  successes INTEGER NOT NULL,
  cost CHECK (typeof(cost) IN ('real', 'integer', 'null')),
  message TEXT NOT NULL,
  PRIMARY KEY (run, number)
);
CREATE TABLE evaluations (
  run INTEGER NOT NULL REFERENCES runs(id),
  number INTEGER NOT NULL CHECK (number >= 0),
  trial INTEGER NOT NULL,
  update_vector BLOB NOT NULL,
  training_episodes INTEGER NOT NULL,
  episodes INTEGER NOT NULL,
  successes INTEGER NOT NULL,
  status TEXT NOT NULL CHECK (status IN ('pending', 'complete')),
  PRIMARY KEY (run, number)
);
CREATE TABLE episodes (
  run INTEGER NOT NULL REFERENCES runs(id),
  episode_set TEXT NOT NULL CHECK (episode_set IN ('training', 'evaluation')),
  owner INTEGER NOT NULL,
  idx INTEGER NOT NULL CHECK (idx >= 0),
  seed TEXT NOT NULL,
  reason TEXT NOT NULL,
  steps INTEGER NOT NULL,
  final_progress CHECK (typeof(final_progress) IN ('real', 'integer', 'null')),
  duration_seconds CHECK (typeof(duration_seconds) IN ('real', 'integer', 'null')),
  message TEXT NOT NULL,
  positions_rows INTEGER NOT NULL,
  positions_cols INTEGER NOT NULL,
  positions BLOB,
  PRIMARY KEY (run, episode_set, owner, idx)
);
CREATE TABLE schema_version (
  version INTEGER PRIMARY KEY,
  description TEXT NOT NULL,
  applied_utc TEXT NOT NULL
);
CREATE TABLE run_holders (
  run INTEGER PRIMARY KEY REFERENCES runs(id),
  pid INTEGER NOT NULL,
  host TEXT NOT NULL,
  since_utc TEXT NOT NULL
);
)sql";

// Aborted attempts of episodes (a robot lost or halted): kept for reports,
// no part of a run's result. `number` counts a run's attempts from 0.
constexpr const char* kSchemaV2 = R"sql(
CREATE TABLE aborted_episodes (
  run INTEGER NOT NULL REFERENCES runs(id),
  number INTEGER NOT NULL CHECK (number >= 0),
  episode_set TEXT NOT NULL CHECK (episode_set IN ('training', 'evaluation')),
  owner INTEGER NOT NULL,
  idx INTEGER NOT NULL CHECK (idx >= 0),
  seed TEXT NOT NULL,
  steps INTEGER NOT NULL,
  final_progress CHECK (typeof(final_progress) IN ('real', 'integer', 'null')),
  duration_seconds CHECK (typeof(duration_seconds) IN ('real', 'integer', 'null')),
  message TEXT NOT NULL,
  PRIMARY KEY (run, number)
);
)sql";

// The progress a success sensor measured, beside the environment's own
// final_progress; NULL = not measured (every row written before version 3).
constexpr const char* kSchemaV3 = R"sql(
ALTER TABLE episodes ADD COLUMN measured_progress
  CHECK (typeof(measured_progress) IN ('real', 'integer', 'null'));
ALTER TABLE aborted_episodes ADD COLUMN measured_progress
  CHECK (typeof(measured_progress) IN ('real', 'integer', 'null'));
)sql";

constexpr Migration kMigrations[] = {
    {"create the runs, run_config, trials, evaluations, episodes, schema_version and run_holders "
     "tables",
     kSchemaV1},
    {"create the aborted_episodes table", kSchemaV2},
    {"add measured_progress to episodes and aborted_episodes", kSchemaV3},
};

}  // namespace

std::span<const Migration> Migrations() { return kMigrations; }

int CurrentSchemaVersion() { return static_cast<int>(Migrations().size()); }

void Migrate(Connection& connection, int from_version, std::span<const Migration> steps,
             const std::string& applied_utc) {
  const int to_version = static_cast<int>(steps.size());
  if (from_version >= to_version) return;
  connection.Write("upgrading the schema", [&] {
    // Read the version again under the write lock: another process opening
    // the same new file at the same moment may have upgraded it already.
    const int current = static_cast<int>(
        connection.QueryInt("PRAGMA user_version", "reading the schema version"));
    if (current >= to_version) return;
    for (int v = std::max(current, from_version); v < to_version; ++v) {
      const Migration& step = steps[static_cast<std::size_t>(v)];
      const std::string context = "upgrading the schema from version " + std::to_string(v) +
                                  " to " + std::to_string(v + 1) + " (" + step.description + ")";
      connection.Exec(step.sql, context);
      // The history of upgrades, for people inspecting a file; user_version
      // stays the authoritative version.
      Statement(connection,
                "INSERT INTO schema_version (version, description, applied_utc) VALUES (?, ?, ?)")
          .Bind(1, v + 1)
          .Bind(2, std::string(step.description))
          .Bind(3, applied_utc)
          .Run(context);
    }
    // Both pragmas write page 1 and so commit or roll back with the steps.
    connection.Exec("PRAGMA application_id = " + std::to_string(kApplicationId),
                    "recording the application id");
    connection.Exec("PRAGMA user_version = " + std::to_string(to_version),
                    "recording the schema version");
  });
}

}  // namespace boptgmm::sqlite
