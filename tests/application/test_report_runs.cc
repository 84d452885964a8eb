// The report use-case on hand-built run histories: base and incumbent
// success with Wilson intervals, episodes_to_80, the learning curve, status
// wording, listings, and unknown run names.

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "application/fake_trial_store.h"
#include "application/fakes.h"
#include "boptgmm/application/report_runs.h"
#include "boptgmm/domain/errors.h"

namespace boptgmm {
namespace {

RunHistory MakeHistory(const std::string& name) {
  RunHistory history;
  history.run.definition.name = name;
  history.run.definition.kind = "bopt";
  history.run.definition.seed = 7;
  history.run.definition.base_policy = testing::MakeLinearGmm(3, {-1.0, -2.0});
  history.run.definition.configuration = {{"task", "drawer"},    {"update", "weights+eig"},
                                          {"episodes", "100"},   {"eval_episodes", "10"},
                                          {"deep_eval_episodes", "50"}, {"seed", "7"}};
  history.run.status = RunStatus::kFinished;
  history.run.wall_seconds = 12.5;
  return history;
}

EvaluationRecord Evaluation(int number, int trial, int training_episodes, int successes,
                            int episodes = 50,
                            EvaluationStatus status = EvaluationStatus::kComplete) {
  EvaluationRecord evaluation;
  evaluation.number = number;
  evaluation.trial = trial;
  evaluation.training_episodes = training_episodes;
  evaluation.episodes = episodes;
  evaluation.successes = successes;
  evaluation.status = status;
  if (number > 0) evaluation.update = Eigen::VectorXd::Constant(2, 0.1 * number);
  return evaluation;
}

// `count` trials of 10 episodes each, all complete, with their episodes stored.
void AddTrials(RunHistory* history, int count, int successes_each) {
  for (int t = 0; t < count; ++t) {
    TrialRecord trial;
    trial.number = static_cast<int>(history->trials.size());
    trial.update = Eigen::Vector2d(0.5, -0.25);
    trial.status = TrialStatus::kComplete;
    trial.episodes = 10;
    trial.successes = successes_each;
    trial.cost = 1.0 - successes_each / 10.0;
    history->trials.push_back(trial);
    for (int i = 0; i < 10; ++i) {
      EpisodeRecord episode;
      episode.set = EpisodeSet::kTraining;
      episode.owner = trial.number;
      episode.index = i;
      episode.reason = i < successes_each ? EpisodeStatus::kSuccess : EpisodeStatus::kHorizon;
      history->episodes.push_back(episode);
    }
  }
}

// Writes `history` through the port, as the optimiser would: trials pending,
// then their episodes, then their outcome.
void StoreHistory(TrialStore& store, const RunHistory& history) {
  const std::string& name = history.run.definition.name;
  store.CreateRun(history.run.definition);
  for (const TrialRecord& trial : history.trials) {
    TrialRecord asked = trial;
    if (trial.status == TrialStatus::kComplete) {
      asked.status = TrialStatus::kPending;
      asked.successes = 0;
      asked.cost = std::numeric_limits<double>::quiet_NaN();
    }
    store.AddTrial(name, asked);
  }
  for (const EvaluationRecord& evaluation : history.evaluations) {
    EvaluationRecord started = evaluation;
    started.status = EvaluationStatus::kPending;
    started.successes = 0;
    store.AddEvaluation(name, started);
    if (evaluation.status == EvaluationStatus::kComplete) {
      store.CompleteEvaluation(name, evaluation.number, evaluation.successes);
    }
  }
  for (const EpisodeRecord& episode : history.episodes) store.AddEpisode(name, episode);
  for (const TrialRecord& trial : history.trials) {
    if (trial.status == TrialStatus::kComplete) {
      store.CompleteTrial(name, trial.number, trial.successes, trial.cost);
    }
  }
  store.SetRunStatus(name, history.run.status, history.run.wall_seconds,
                     history.run.status_message);
}

}  // namespace

TEST_CASE("Wilson intervals of reports match published figures", "[application][report]") {
  // Newcombe (1998), Table I: 0/10 → [0, 0.2775]; the standard 8/10 and 5/10.
  const SuccessEstimate none = EstimateSuccess(0, 10);
  CHECK(none.rate == 0.0);
  CHECK(none.interval.low == 0.0);
  CHECK(none.interval.high == Approx(0.2775).margin(5e-5));
  const SuccessEstimate eight = EstimateSuccess(8, 10);
  CHECK(eight.rate == 0.8);
  CHECK(eight.interval.low == Approx(0.4902).margin(5e-5));
  CHECK(eight.interval.high == Approx(0.9433).margin(5e-5));
  const SuccessEstimate half = EstimateSuccess(5, 10);
  CHECK(half.interval.low == Approx(0.2366).margin(5e-5));
  CHECK(half.interval.high == Approx(0.7634).margin(5e-5));
  const SuccessEstimate all = EstimateSuccess(50, 50);
  CHECK(all.interval.low == Approx(0.92865).margin(5e-5));
  CHECK(all.interval.high == 1.0);
  CHECK(EstimateSuccess(0, 0).rate == 0.0);
  CHECK_THROWS_AS(EstimateSuccess(11, 10), InvalidArgument);
}

TEST_CASE("a report reads base, incumbent, curve and the first 80 % from the history",
          "[application][report]") {
  RunHistory history = MakeHistory("drawer-1");
  AddTrials(&history, 6, 4);  // 60 training episodes stored
  history.trials[5].status = TrialStatus::kPending;
  TrialRecord invalid;
  invalid.number = 6;
  invalid.status = TrialStatus::kInvalid;
  invalid.cost = 1.0;
  history.trials.push_back(invalid);
  history.evaluations = {Evaluation(0, -1, 0, 20),   // base 40 %
                         Evaluation(1, 0, 10, 30),   // 60 %
                         Evaluation(2, 2, 30, 41),   // 82 %: first ≥ 80 %
                         Evaluation(3, 4, 50, 45)};  // 90 %

  history.aborted.resize(2);  // two aborted attempts, kept apart
  history.aborted[0].measured_progress = 0.25;  // not a judged episode
  // A success sensor judged three stored episodes (-0.0 is a measurement).
  history.episodes[3].measured_progress = 0.5;
  history.episodes[17].measured_progress = -0.0;
  history.episodes[42].measured_progress = 1.0 / 3.0;
  const RunReport report = MakeRunReport(history, false);
  CHECK(report.aborted_episodes == 2);
  CHECK(report.sensed_episodes == 3);
  CHECK(MakeRunReport(MakeHistory("plain"), false).sensed_episodes == 0);
  CHECK(report.name == "drawer-1");
  CHECK(report.kind == "bopt");
  CHECK(report.task == "drawer");
  CHECK(report.update == "weights+eig");
  CHECK(report.seed == 7);
  CHECK(report.StatusText() == "finished");
  REQUIRE(report.base.has_value());
  CHECK(report.base->successes == 20);
  CHECK(report.base->episodes == 50);
  CHECK(report.base->rate == 0.4);
  CHECK(report.base->interval.low == Approx(0.27608389730256544).epsilon(1e-12));
  CHECK(report.base->interval.high == Approx(0.5381856225241064).epsilon(1e-12));
  REQUIRE(report.incumbent.has_value());
  CHECK(report.incumbent->evaluation == 3);
  CHECK(report.incumbent->trial == 4);
  CHECK(report.incumbent->training_episodes == 50);
  CHECK(report.incumbent->success.rate == 0.9);
  CHECK(report.incumbent->update.size() == 2);
  CHECK(report.incumbent->update(0) == 0.1 * 3);
  REQUIRE(report.episodes_to_80.has_value());
  CHECK(*report.episodes_to_80 == 30);
  CHECK(report.training_episodes == 60);
  REQUIRE(report.training_budget.has_value());
  CHECK(*report.training_budget == 100);
  CHECK(report.Progress() == std::optional<double>(0.6));
  CHECK(report.eval_episodes == std::optional<int>(10));
  CHECK(report.deep_eval_episodes == std::optional<int>(50));
  CHECK(report.trials.complete == 5);
  CHECK(report.trials.pending == 1);
  CHECK(report.trials.invalid == 1);
  CHECK(report.trials.total() == 7);
  CHECK(report.evaluations == 4);
  CHECK(report.evaluations_complete == 4);
  CHECK(report.wall_seconds == 12.5);
  REQUIRE(report.curve.size() == 4);
  CHECK(report.curve[2].evaluation == 2);
  CHECK(report.curve[2].trial == 2);
  CHECK(report.curve[2].training_episodes == 30);
  CHECK(report.curve[2].success.successes == 41);
  CHECK(report.curve[2].success.rate == 0.82);
  CHECK(report.trial_records.size() == 7);
  CHECK(report.evaluation_records.size() == 4);
}

TEST_CASE("exactly 80 % counts as reached", "[application][report]") {
  RunHistory history = MakeHistory("exact");
  AddTrials(&history, 3, 5);
  history.evaluations = {Evaluation(0, -1, 0, 10),
                         Evaluation(1, 0, 10, 39),   // 78 %: not yet
                         Evaluation(2, 1, 20, 40)};  // exactly 80 %
  RunReport report = MakeRunReport(history, false);
  CHECK(report.episodes_to_80 == std::optional<int>(20));

  // 4 of 5 episodes is also exactly 80 %, as a double rate of 0.8.
  history.evaluations[1] = Evaluation(1, 0, 10, 4, 5);
  report = MakeRunReport(history, false);
  CHECK(report.curve[1].success.rate == 0.8);
  CHECK(report.episodes_to_80 == std::optional<int>(10));
}

TEST_CASE("a base policy already at 80 % reaches it at 0 episodes", "[application][report]") {
  RunHistory history = MakeHistory("easy");
  history.evaluations = {Evaluation(0, -1, 0, 45)};
  const RunReport report = MakeRunReport(history, false);
  CHECK(report.episodes_to_80 == std::optional<int>(0));
  REQUIRE(report.incumbent.has_value());
  CHECK(report.incumbent->evaluation == 0);
  CHECK(report.incumbent->trial == -1);
  CHECK(report.incumbent->success.rate == 0.9);
}

TEST_CASE("a pending deep evaluation is ignored", "[application][report]") {
  RunHistory history = MakeHistory("pending");
  AddTrials(&history, 4, 9);
  history.evaluations = {Evaluation(0, -1, 0, 25),
                         Evaluation(1, 1, 20, 35),
                         // Started at 40 episodes, 48 successes counted so far: not a result yet.
                         Evaluation(2, 3, 40, 48, 50, EvaluationStatus::kPending)};
  history.run.status = RunStatus::kRunning;
  const RunReport report = MakeRunReport(history, true);
  CHECK(report.StatusText() == "running");
  REQUIRE(report.incumbent.has_value());
  CHECK(report.incumbent->evaluation == 1);
  CHECK(report.incumbent->success.rate == 0.7);
  CHECK_FALSE(report.episodes_to_80.has_value());
  CHECK(report.curve.size() == 2);
  CHECK(report.evaluations == 3);
  CHECK(report.evaluations_complete == 2);
}

TEST_CASE("a run without an incumbent stands by its base policy", "[application][report]") {
  RunHistory history = MakeHistory("stuck");
  AddTrials(&history, 2, 0);
  history.evaluations = {Evaluation(0, -1, 0, 10)};
  history.run.status = RunStatus::kRunning;
  const RunReport report = MakeRunReport(history, false);
  CHECK(report.StatusText() == "stopped unexpectedly");
  REQUIRE(report.incumbent.has_value());
  CHECK(report.incumbent->evaluation == 0);
  CHECK(report.incumbent->update.size() == 0);
  CHECK(report.incumbent->success.rate == report.base->rate);
  CHECK_FALSE(report.episodes_to_80.has_value());
  CHECK(report.training_episodes == 20);

  // Before even the base is evaluated there is nothing to quote.
  history.evaluations = {Evaluation(0, -1, 0, 3, 50, EvaluationStatus::kPending)};
  const RunReport fresh = MakeRunReport(history, false);
  CHECK_FALSE(fresh.base.has_value());
  CHECK_FALSE(fresh.incumbent.has_value());
  CHECK(fresh.curve.empty());
  const RunListing line = MakeRunListing(fresh);
  CHECK_FALSE(line.incumbent_success.has_value());
}

TEST_CASE("a configuration without a usable budget gives no progress", "[application][report]") {
  RunHistory history = MakeHistory("odd");
  history.run.definition.configuration = {{"episodes", "12.5"}, {"eval_episodes", "x"}};
  const RunReport report = MakeRunReport(history, false);
  CHECK_FALSE(report.training_budget.has_value());
  CHECK_FALSE(report.Progress().has_value());
  CHECK_FALSE(report.eval_episodes.has_value());
  CHECK(report.task.empty());
  CHECK(report.StatusText() == "finished");
  history.run.status = RunStatus::kInterrupted;
  CHECK(MakeRunReport(history, false).StatusText() == "interrupted");
}

TEST_CASE("inconsistent stored counts are refused with the values", "[application][report]") {
  RunHistory history = MakeHistory("bad");
  history.evaluations = {Evaluation(0, -1, 0, 60, 50)};
  CHECK_THROWS_WITH(MakeRunReport(history, false), Catch::Contains("successes = 60"));
}

TEST_CASE("listings and reports come from the store by name", "[application][report]") {
  RunHistory first = MakeHistory("first");
  AddTrials(&first, 3, 8);
  first.evaluations = {Evaluation(0, -1, 0, 20), Evaluation(1, 0, 10, 42)};
  RunHistory alive = MakeHistory("alive");
  alive.run.status = RunStatus::kRunning;
  AddTrials(&alive, 1, 2);
  alive.evaluations = {Evaluation(0, -1, 0, 15)};
  testing::InMemoryTrialStore store("test.db");
  StoreHistory(store, first);
  StoreHistory(store, alive);
  store.foreign_locks.insert("alive");  // another process is writing it

  const std::vector<RunListing> listings = ListRuns(store);
  REQUIRE(listings.size() == 2);
  CHECK(listings[0].name == "first");
  CHECK(listings[0].status == "finished");
  CHECK(listings[0].training_episodes == 30);
  CHECK(listings[0].progress == std::optional<double>(0.3));
  CHECK(listings[0].trials.complete == 3);
  REQUIRE(listings[0].incumbent_success.has_value());
  CHECK(listings[0].incumbent_success->rate == 0.84);
  CHECK(listings[0].incumbent_evaluation == 1);
  CHECK(listings[1].name == "alive");
  CHECK(listings[1].status == "running");
  CHECK(listings[1].incumbent_success->rate == 0.3);

  const std::vector<RunReport> chosen = ReportRuns(store, {"alive"});
  REQUIRE(chosen.size() == 1);
  CHECK(chosen[0].name == "alive");
  CHECK(chosen[0].locked);
  CHECK(ReportRuns(store, {}).size() == 2);
  const std::vector<RunReport> twice = ReportRuns(store, {"alive", "first", "alive"});
  REQUIRE(twice.size() == 2);
  CHECK(twice[0].name == "alive");
  CHECK(twice[1].name == "first");

  CHECK_THROWS_AS(ReportRuns(store, {"first", "typo"}), TrialStoreError);
  try {
    ReportRuns(store, {"first", "typo"});
  } catch (const TrialStoreError& e) {
    CHECK(e.kind() == TrialStoreError::Kind::kNotFound);
    CHECK(std::string(e.what()) ==
          "test.db: no run named 'typo' (known runs: first, alive)");
  }
}

}  // namespace boptgmm

namespace boptgmm {
namespace {

TEST_CASE("the training budget is what whole trials can spend", "[application][report]") {
  RunHistory history = MakeHistory("drawer-2");
  history.run.definition.configuration = {{"episodes", "500"}, {"eval_episodes", "8"}};
  const RunReport report = MakeRunReport(history, false);
  REQUIRE(report.training_budget.has_value());
  CHECK(*report.training_budget == 496);
}

}  // namespace
}  // namespace boptgmm
