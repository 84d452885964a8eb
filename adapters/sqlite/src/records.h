#pragma once
// The rows of the store's tables as the port's records: one function per
// record and direction, each with its SQL. Transactions, existence checks and
// the port's contract checks are the caller's (sqlite_trial_store.cc).

#include <cstdint>
#include <string>
#include <vector>

#include "boptgmm/application/ports/trial_store.h"
#include "connection.h"

namespace boptgmm::sqlite {

/// The runs columns ReadRun decodes, as "SELECT … FROM runs "; append a
/// WHERE or ORDER BY clause. Column 0 is the run's id.
extern const char* const kSelectRuns;

/// The run in the current row of a kSelectRuns statement, with its
/// configuration. @throws TrialStoreError kCorrupt naming the row and column.
RunRecord ReadRun(Connection& db, const Statement& row);

/// Inserts the run (status running, updated_utc = created_utc) and its
/// configuration; returns its id.
std::int64_t InsertRun(Connection& db, const RunDefinition& run, const std::string& context);

void InsertTrial(Connection& db, std::int64_t run_id, const TrialRecord& trial,
                 const std::string& context);
void InsertEvaluation(Connection& db, std::int64_t run_id, const EvaluationRecord& evaluation,
                      const std::string& context);
void InsertEpisode(Connection& db, std::int64_t run_id, const EpisodeRecord& episode,
                   const std::string& context);

/// The run's trials in number order, evaluations in number order, and
/// episodes ordered by (set, owner, index). `run` names the run in messages.
/// @throws TrialStoreError kCorrupt naming the row and column.
std::vector<TrialRecord> ReadTrials(Connection& db, std::int64_t run_id, const std::string& run,
                                    const std::string& context);
std::vector<EvaluationRecord> ReadEvaluations(Connection& db, std::int64_t run_id,
                                              const std::string& run,
                                              const std::string& context);
// Stores an aborted attempt as the run's next attempt number.
void InsertAbortedEpisode(Connection& db, std::int64_t run_id, const EpisodeRecord& episode,
                          const std::string& context);
// A run's aborted attempts in number order; none in a schema-1 file.
std::vector<EpisodeRecord> ReadAbortedEpisodes(Connection& db, std::int64_t run_id,
                                               const std::string& run,
                                               const std::string& context);
std::vector<EpisodeRecord> ReadEpisodes(Connection& db, std::int64_t run_id,
                                        const std::string& run, const std::string& context);

}  // namespace boptgmm::sqlite
