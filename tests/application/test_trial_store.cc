// The in-memory TrialStore: the port contract, and the test knobs the
// use-case tests rely on.

#include <memory>

#include <catch2/catch.hpp>

#include "application/fake_trial_store.h"
#include "contracts/trial_store_contract.h"

namespace boptgmm {
namespace {

using testing::InMemoryTrialStore;
using Kind = TrialStoreError::Kind;

TEST_CASE("InMemoryTrialStore keeps the TrialStore contract", "[application][trial_store]") {
  testing::CheckTrialStoreContract([] { return std::make_unique<InMemoryTrialStore>(); });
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

TEST_CASE("InMemoryTrialStore records now_utc as the status time", "[application][trial_store]") {
  InMemoryTrialStore store;
  store.now_utc = "2026-12-15T01:02:03Z";
  store.CreateRun(testing::contract::MakeRun("run"));
  store.SetRunStatus("run", RunStatus::kFinished, 2.0, "");
  CHECK(store.FindRun("run")->updated_utc == "2026-12-15T01:02:03Z");
}

}  // namespace
}  // namespace boptgmm
