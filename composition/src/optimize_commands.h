#pragma once
// The main job's sub-commands (optimize_command.cc). Same contract as
// commands.h: argv[0] is the command name, the result is the exit code
// (130 when a run was interrupted by Ctrl-C or SIGTERM).

#include <optional>
#include <string>

#include "boptgmm/domain/gmm.h"
#include "boptgmm/infrastructure/log.h"

namespace boptgmm::cli {

/// `optimize [options]`: improve a policy on a simulated task into a SQLite store.
int RunOptimize(int argc, char** argv);
/// `resume --run NAME [--db FILE]`: continue a stored run exactly where it stopped.
int RunResume(int argc, char** argv);
/// `graph [optimize options]`: the optimize command's component graph as DOT.
int RunGraph(int argc, char** argv);
/// `export --run NAME --out FILE [--evaluation N]`: a stored policy as JSON.
int RunExport(int argc, char** argv);

/// A policy a stored run deep-evaluated.
struct StoredPolicy {
  std::optional<Gmm> gmm;
  /// The run's task.
  std::string task;
  /// Which deep evaluation (0: the base policy).
  int evaluation = 0;
  /// "<db>: run '<name>' evaluation N (incumbent)", for messages and provenance.
  std::string description;
};

/// Loads the policy of deep evaluation `evaluation` (default: the incumbent)
/// of run `run` in the database `db`, opened read-only. An online-gmm run's
/// demonstrations are recorded or read again to rebuild its refit.
/// @throws ExternalError for a missing database or run, UsageError for a
///         missing evaluation.
StoredPolicy LoadStoredPolicy(const std::string& db, const std::string& run,
                              std::optional<int> evaluation, LogLevel log_level);

}  // namespace boptgmm::cli
