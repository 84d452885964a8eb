// The in-memory TrialStore: the port contract, and the test knobs the
// use-case tests rely on.

#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "application/fake_trial_store.h"
#include "contracts/trial_store_contract.h"

namespace boptgmm {
namespace {

using testing::InMemoryTrialStore;
using Kind = TrialStoreError::Kind;

TEST_CASE("InMemoryTrialStore keeps the TrialStore contract", "[application][trial_store]") {
  testing::CheckTrialStoreContract([](const Clock& clock) {
    return std::make_unique<InMemoryTrialStore>("in-memory trial store", clock);
  });
}

// Counts the Do-method calls that reach an implementation: the port's
// public methods must refuse invalid arguments before any of them.
class CountingStore final : public TrialStore {
 public:
  int calls = 0;

 private:
  void DoCreateRun(const RunDefinition&) override { ++calls; }
  std::optional<RunRecord> DoFindRun(const std::string&) override { return ++calls, std::nullopt; }
  std::vector<RunRecord> DoListRuns() override { return ++calls, std::vector<RunRecord>(); }
  std::unique_ptr<RunLock> DoLockRun(const std::string&) override { return ++calls, nullptr; }
  bool DoIsRunLocked(const std::string&) override { return ++calls, false; }
  void DoSetRunStatus(const std::string&, RunStatus, double, const std::string&) override {
    ++calls;
  }
  void DoAddTrial(const std::string&, const TrialRecord&) override { ++calls; }
  void DoCompleteTrial(const std::string&, int, int, double) override { ++calls; }
  void DoAddEvaluation(const std::string&, const EvaluationRecord&) override { ++calls; }
  void DoCompleteEvaluation(const std::string&, int, int) override { ++calls; }
  void DoAddEpisode(const std::string&, const EpisodeRecord&) override { ++calls; }
  void DoAddAbortedEpisode(const std::string&, const EpisodeRecord&) override { ++calls; }
  RunHistory DoLoadHistory(const std::string&) override { return ++calls, RunHistory{}; }
  std::string DoDescribe() const override { return "counting store"; }
};

TEST_CASE("TrialStore refuses invalid arguments before its implementation sees them",
          "[application][trial_store]") {
  CountingStore store;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EpisodeRecord running_episode = testing::contract::MakeEpisode(EpisodeSet::kTraining, 0, 0, 1);
  running_episode.reason = EpisodeStatus::kRunning;
  TrialRecord costed = testing::contract::MakeTrial(0, Eigen::VectorXd());
  costed.cost = 1.0;
  CHECK_THROWS_AS(store.FindRun("a b"), InvalidArgument);
  CHECK_THROWS_AS(store.IsRunLocked(""), InvalidArgument);
  CHECK_THROWS_AS(store.LoadHistory("x/y"), InvalidArgument);
  CHECK_THROWS_AS(store.LockRun(std::string(65, 'r')), InvalidArgument);
  CHECK_THROWS_AS(store.CreateRun(testing::contract::MakeRun("bad name")), InvalidArgument);
  CHECK_THROWS_AS(store.SetRunStatus("run", RunStatus::kFinished, nan, ""), InvalidArgument);
  CHECK_THROWS_AS(store.AddTrial("run", costed), InvalidArgument);
  CHECK_THROWS_AS(store.CompleteTrial("run", 0, -1, 0.5), InvalidArgument);
  CHECK_THROWS_AS(store.AddEvaluation("run", testing::contract::MakeEvaluation(0, 2, -3)),
                  InvalidArgument);
  CHECK_THROWS_AS(store.CompleteEvaluation("run", -1, 0), InvalidArgument);
  CHECK_THROWS_AS(store.AddEpisode("run", running_episode), InvalidArgument);
  CHECK(store.calls == 0);
  // Valid calls reach it, once each.
  store.FindRun("run");
  store.ListRuns();
  store.IsRunLocked("run");
  store.LoadHistory("run");
  store.LockRun("run");
  store.CreateRun(testing::contract::MakeRun("run"));
  store.SetRunStatus("run", RunStatus::kFinished, 1.0, "");
  store.AddTrial("run", testing::contract::MakeTrial(0, Eigen::VectorXd()));
  store.CompleteTrial("run", 0, 1, 0.5);
  store.AddEvaluation("run", testing::contract::MakeEvaluation(0, 2));
  store.CompleteEvaluation("run", 0, 1);
  store.AddEpisode("run", testing::contract::MakeEpisode(EpisodeSet::kTraining, 0, 0, 1));
  CHECK(store.calls == 12);
  CHECK(store.Describe() == "counting store");
}

TEST_CASE("InMemoryTrialStore fail_next_write fails one write and changes nothing",
          "[application][trial_store]") {
  InMemoryTrialStore store;
  store.CreateRun(testing::contract::MakeRun("run"));
  store.AddTrial("run", testing::contract::MakeTrial(0, Eigen::VectorXd(), 2));
  CHECK(store.mutating_calls() == 2);
  CHECK(store.committed_writes() == 2);

  store.fail_next_write = Kind::kFull;
  try {
    store.AddEpisode("run",
                     testing::contract::MakeEpisode(EpisodeSet::kTraining, 0, 0, 1));
    FAIL("no exception");
  } catch (const TrialStoreError& e) {
    CHECK(e.kind() == Kind::kFull);
  }
  CHECK_FALSE(store.fail_next_write.has_value());
  CHECK(store.episode_count("run") == 0);
  CHECK(store.mutating_calls() == 3);
  CHECK(store.committed_writes() == 2);

  // The knob is spent: the same call now succeeds.
  store.AddEpisode("run", testing::contract::MakeEpisode(EpisodeSet::kTraining, 0, 0, 1));
  CHECK(store.episode_count("run") == 1);
  CHECK(store.committed_writes() == 3);
}

TEST_CASE("InMemoryTrialStore foreign_locks stand for another live writer",
          "[application][trial_store]") {
  InMemoryTrialStore store;
  store.CreateRun(testing::contract::MakeRun("run"));
  store.foreign_locks.insert("run");
  CHECK(store.IsRunLocked("run"));
  try {
    store.LockRun("run");
    FAIL("no exception");
  } catch (const TrialStoreError& e) {
    CHECK(e.kind() == Kind::kLocked);
    CHECK(std::string(e.what()).find("pid 4242") != std::string::npos);
  }
  store.foreign_locks.clear();
  CHECK(store.LockRun("run") != nullptr);
}

TEST_CASE("InMemoryTrialStore records its clock's time as the status time", "[application][trial_store]") {
  InMemoryTrialStore store;
  store.clock.utc = "2026-12-15T01:02:03Z";
  store.CreateRun(testing::contract::MakeRun("run"));
  store.SetRunStatus("run", RunStatus::kFinished, 2.0, "");
  CHECK(store.FindRun("run")->updated_utc == "2026-12-15T01:02:03Z");
}

}  // namespace
}  // namespace boptgmm
