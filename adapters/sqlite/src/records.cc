#include "records.h"

#include <optional>
#include <utility>

#include "codec.h"
#include "row_reader.h"

namespace boptgmm::sqlite {
namespace {

std::string RunLabel(const std::string& name) { return "run '" + name + "'"; }

// The measured_progress column, or NULL (not measured) in a file older than
// schema 3, which a read-only open reads as it is.
const char* MeasuredProgressColumn(Connection& db, const std::string& context) {
  return db.QueryInt("PRAGMA user_version", context) < 3 ? "NULL" : "measured_progress";
}

}  // namespace

const char* const kSelectRuns =
    "SELECT id, name, seed, kind, software_version, created_utc, updated_utc, status, "
    "status_message, wall_seconds, policy_components, policy_state_dim, policy FROM runs ";

RunRecord ReadRun(Connection& db, const Statement& row) {
  const std::int64_t id = row.Int(0);
  const std::string name = row.Text(1);
  const RowReader read(row, db.path(), "table runs, " + RunLabel(name));
  RunDefinition definition{.name = name,
                           .seed = read.Seed(2),
                           .kind = read.Text(3, "kind"),
                           .configuration = {},
                           .base_policy = std::nullopt,
                           .software_version = read.Text(4, "software_version"),
                           .created_utc = read.Text(5, "created_utc")};
  const auto [policy, policy_size] = read.Blob(12, "policy");
  try {
    definition.base_policy = DecodePolicy(policy, policy_size, read.Int(10, "policy_components"),
                                          read.Int(11, "policy_state_dim"));
  } catch (const InvalidArgument& e) {
    read.Corrupt(std::string("the base policy does not decode: ") + e.what());
  }
  Statement config(db, "SELECT key, value FROM run_config WHERE run = ? ORDER BY position");
  config.Bind(1, id);
  while (config.Step("reading the configuration of " + RunLabel(name))) {
    const RowReader entry(config, db.path(), "table run_config, " + RunLabel(name));
    definition.configuration.emplace_back(entry.Text(0, "key"), entry.Text(1, "value"));
  }
  return RunRecord{.definition = std::move(definition),
                   .status = read.Status<RunStatus>(7, "status", RunStatusFromString),
                   .wall_seconds = read.ExactDouble(9, "wall_seconds"),
                   .status_message = read.Text(8, "status_message"),
                   .updated_utc = read.Text(6, "updated_utc")};
}

std::int64_t InsertRun(Connection& db, const RunDefinition& run, const std::string& context) {
  const Gmm& policy = *run.base_policy;
  Statement(db,
            "INSERT INTO runs (name, seed, kind, software_version, created_utc, updated_utc, "
            "status, status_message, wall_seconds, policy_components, policy_state_dim, policy) "
            "VALUES (?, ?, ?, ?, ?, ?, ?, '', 0.0, ?, ?, ?)")
      .Bind(1, run.name)
      .Bind(2, SeedToText(run.seed))
      .Bind(3, run.kind)
      .Bind(4, run.software_version)
      .Bind(5, run.created_utc)
      .Bind(6, run.created_utc)
      .Bind(7, std::string(ToString(RunStatus::kRunning)))
      .Bind(8, policy.num_components())
      .Bind(9, policy.state_dim())
      .Bind(10, EncodePolicy(policy))
      .Run(context);
  const std::int64_t id = sqlite3_last_insert_rowid(db.handle());
  Statement entry(db, "INSERT INTO run_config (run, position, key, value) VALUES (?, ?, ?, ?)");
  for (std::size_t i = 0; i < run.configuration.size(); ++i) {
    entry.Bind(1, id)
        .Bind(2, static_cast<std::int64_t>(i))
        .Bind(3, run.configuration[i].first)
        .Bind(4, run.configuration[i].second)
        .Run(context);
  }
  return id;
}

void InsertTrial(Connection& db, std::int64_t run_id, const TrialRecord& trial,
                 const std::string& context) {
  Statement(db,
            "INSERT INTO trials (run, number, update_vector, status, episodes, successes, cost, "
            "message) VALUES (?, ?, ?, ?, ?, ?, ?, ?)")
      .Bind(1, run_id)
      .Bind(2, trial.number)
      .Bind(3, EncodeVector(trial.update))
      .Bind(4, std::string(ToString(trial.status)))
      .Bind(5, trial.episodes)
      .Bind(6, trial.successes)
      .BindDouble(7, trial.cost)
      .Bind(8, trial.message)
      .Run(context);
}

void InsertEvaluation(Connection& db, std::int64_t run_id, const EvaluationRecord& evaluation,
                      const std::string& context) {
  Statement(db,
            "INSERT INTO evaluations (run, number, trial, update_vector, training_episodes, "
            "episodes, successes, status) VALUES (?, ?, ?, ?, ?, ?, ?, ?)")
      .Bind(1, run_id)
      .Bind(2, evaluation.number)
      .Bind(3, evaluation.trial)
      .Bind(4, EncodeVector(evaluation.update))
      .Bind(5, evaluation.training_episodes)
      .Bind(6, evaluation.episodes)
      .Bind(7, evaluation.successes)
      .Bind(8, std::string(ToString(evaluation.status)))
      .Run(context);
}

void InsertEpisode(Connection& db, std::int64_t run_id, const EpisodeRecord& episode,
                   const std::string& context) {
  Statement insert(db,
                   "INSERT INTO episodes (run, episode_set, owner, idx, seed, reason, steps, "
                   "final_progress, duration_seconds, message, positions_rows, positions_cols, "
                   "positions, measured_progress) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, "
                   "?)");
  insert.Bind(1, run_id)
      .Bind(2, std::string(ToString(episode.set)))
      .Bind(3, episode.owner)
      .Bind(4, episode.index)
      .Bind(5, SeedToText(episode.seed))
      .Bind(6, std::string(ToString(episode.reason)))
      .Bind(7, episode.steps)
      .BindDouble(8, episode.final_progress)
      .BindDouble(9, episode.duration_seconds)
      .Bind(10, episode.message)
      .Bind(11, static_cast<std::int64_t>(episode.positions.rows()))
      .Bind(12, static_cast<std::int64_t>(episode.positions.cols()));
  if (episode.positions.size() == 0) {
    insert.BindNull(13);
  } else {
    insert.Bind(13, EncodeMatrix(episode.positions));
  }
  insert.BindDouble(14, episode.measured_progress);
  insert.Run(context);
}

void InsertAbortedEpisode(Connection& db, std::int64_t run_id, const EpisodeRecord& episode,
                          const std::string& context) {
  Statement insert(db,
                   "INSERT INTO aborted_episodes (run, number, episode_set, owner, idx, seed, "
                   "steps, final_progress, duration_seconds, message, measured_progress) VALUES "
                   "(?, (SELECT count(*) FROM aborted_episodes WHERE run = ?), ?, ?, ?, ?, ?, ?, "
                   "?, ?, ?)");
  insert.Bind(1, run_id)
      .Bind(2, run_id)
      .Bind(3, std::string(ToString(episode.set)))
      .Bind(4, episode.owner)
      .Bind(5, episode.index)
      .Bind(6, SeedToText(episode.seed))
      .Bind(7, episode.steps)
      .BindDouble(8, episode.final_progress)
      .BindDouble(9, episode.duration_seconds)
      .Bind(10, episode.message)
      .BindDouble(11, episode.measured_progress);
  insert.Run(context);
}

std::vector<TrialRecord> ReadTrials(Connection& db, std::int64_t run_id, const std::string& run,
                                    const std::string& context) {
  std::vector<TrialRecord> trials;
  Statement rows(db,
                 "SELECT number, update_vector, status, episodes, successes, cost, message "
                 "FROM trials WHERE run = ? ORDER BY number");
  rows.Bind(1, run_id);
  while (rows.Step(context)) {
    const RowReader read(rows, db.path(),
                         "table trials, " + RunLabel(run) + " trial " + std::to_string(rows.Int(0)));
    trials.push_back(TrialRecord{.number = read.Int32(0, "number"),
                                 .update = read.Vector(1, "update_vector"),
                                 .status = read.Status<TrialStatus>(2, "status", TrialStatusFromString),
                                 .episodes = read.Int32(3, "episodes"),
                                 .successes = read.Int32(4, "successes"),
                                 .cost = read.ExactDouble(5, "cost"),
                                 .message = read.Text(6, "message")});
  }
  return trials;
}

std::vector<EvaluationRecord> ReadEvaluations(Connection& db, std::int64_t run_id,
                                              const std::string& run,
                                              const std::string& context) {
  std::vector<EvaluationRecord> evaluations;
  Statement rows(db,
                 "SELECT number, trial, update_vector, training_episodes, episodes, successes, "
                 "status FROM evaluations WHERE run = ? ORDER BY number");
  rows.Bind(1, run_id);
  while (rows.Step(context)) {
    const RowReader read(rows, db.path(),
                         "table evaluations, " + RunLabel(run) + " evaluation " +
                             std::to_string(rows.Int(0)));
    evaluations.push_back(EvaluationRecord{
        .number = read.Int32(0, "number"),
        .trial = read.Int32(1, "trial"),
        .update = read.Vector(2, "update_vector"),
        .training_episodes = read.Int32(3, "training_episodes"),
        .episodes = read.Int32(4, "episodes"),
        .successes = read.Int32(5, "successes"),
        .status = read.Status<EvaluationStatus>(6, "status", EvaluationStatusFromString)});
  }
  return evaluations;
}

std::vector<EpisodeRecord> ReadEpisodes(Connection& db, std::int64_t run_id,
                                        const std::string& run, const std::string& context) {
  std::vector<EpisodeRecord> episodes;
  // 'training' sorts after 'evaluation' as text; the port orders training first.
  const std::string select =
      std::string("SELECT episode_set, owner, idx, seed, reason, steps, final_progress, "
                  "duration_seconds, message, positions_rows, positions_cols, positions, ") +
      MeasuredProgressColumn(db, context) +
      " FROM episodes WHERE run = ? ORDER BY CASE episode_set WHEN 'training' THEN 0 ELSE 1 END, "
      "owner, idx";
  Statement rows(db, select.c_str());
  rows.Bind(1, run_id);
  while (rows.Step(context)) {
    const std::string set_text = rows.Text(0);
    const RowReader read(rows, db.path(),
                         "table episodes, " + RunLabel(run) + " " + set_text + " " +
                             std::to_string(rows.Int(1)) + " episode " +
                             std::to_string(rows.Int(2)));
    EpisodeSet set = EpisodeSet::kTraining;
    if (set_text == ToString(EpisodeSet::kEvaluation)) {
      set = EpisodeSet::kEvaluation;
    } else if (set_text != ToString(EpisodeSet::kTraining)) {
      read.Corrupt("episode_set '" + set_text + "' is neither training nor evaluation");
    }
    const std::int64_t shape_rows = read.Int(9, "positions_rows");
    const std::int64_t shape_cols = read.Int(10, "positions_cols");
    const auto [data, size] = read.Blob(11, "positions", /*nullable=*/true);
    std::optional<Eigen::MatrixXd> positions = DecodeMatrix(data, size, shape_rows, shape_cols);
    if (!positions) {
      read.Corrupt("positions has " + std::to_string(size) + " bytes, not " +
                   std::to_string(shape_rows) + " x " + std::to_string(shape_cols) + " doubles");
    }
    episodes.push_back(
        EpisodeRecord{.set = set,
                      .owner = read.Int32(1, "owner"),
                      .index = read.Int32(2, "idx"),
                      .seed = read.Seed(3),
                      .reason = read.Status<EpisodeStatus>(4, "reason", EpisodeReasonFromString),
                      .steps = read.Int32(5, "steps"),
                      .final_progress = read.ExactDouble(6, "final_progress"),
                      .measured_progress = read.ExactDouble(12, "measured_progress"),
                      .duration_seconds = read.ExactDouble(7, "duration_seconds"),
                      .message = read.Text(8, "message"),
                      .positions = std::move(*positions)});
  }
  return episodes;
}

std::vector<EpisodeRecord> ReadAbortedEpisodes(Connection& db, std::int64_t run_id,
                                               const std::string& run,
                                               const std::string& context) {
  std::vector<EpisodeRecord> aborted;
  if (db.QueryInt("PRAGMA user_version", context) < 2) return aborted;  // schema 1 has none
  const std::string select = std::string("SELECT episode_set, owner, idx, seed, steps, "
                                         "final_progress, duration_seconds, message, number, ") +
                             MeasuredProgressColumn(db, context) +
                             " FROM aborted_episodes WHERE run = ? ORDER BY number";
  Statement rows(db, select.c_str());
  rows.Bind(1, run_id);
  while (rows.Step(context)) {
    const std::string set_text = rows.Text(0);
    const RowReader read(rows, db.path(),
                         "table aborted_episodes, " + RunLabel(run) + " attempt " +
                             std::to_string(rows.Int(8)));
    EpisodeSet set = EpisodeSet::kTraining;
    if (set_text == ToString(EpisodeSet::kEvaluation)) {
      set = EpisodeSet::kEvaluation;
    } else if (set_text != ToString(EpisodeSet::kTraining)) {
      read.Corrupt("episode_set '" + set_text + "' is neither training nor evaluation");
    }
    aborted.push_back(EpisodeRecord{.set = set,
                                    .owner = read.Int32(1, "owner"),
                                    .index = read.Int32(2, "idx"),
                                    .seed = read.Seed(3),
                                    .reason = EpisodeStatus::kAborted,
                                    .steps = read.Int32(4, "steps"),
                                    .final_progress = read.ExactDouble(5, "final_progress"),
                                    .measured_progress =
                                        read.ExactDouble(9, "measured_progress"),
                                    .duration_seconds = read.ExactDouble(6, "duration_seconds"),
                                    .message = read.Text(7, "message"),
                                    .positions = {}});
  }
  return aborted;
}

}  // namespace boptgmm::sqlite
