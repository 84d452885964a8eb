#pragma once
// The TrialStore contract: behaviour every implementation (the in-memory fake,
// the SQLite store) must show through the port alone.
//
// Use inside a TEST_CASE:
//   TEST_CASE("InMemoryTrialStore keeps the TrialStore contract", "[application][trial_store]") {
//     CheckTrialStoreContract([](const Clock& clock) {
//       return std::make_unique<InMemoryTrialStore>("store", clock);
//     });
//   }
// Each case is a SECTION, so Catch2 reruns the TEST_CASE body once per case and
// the factory must give a fresh, empty store each time it is called in a new run,
// taking its times from `clock` (which outlives the store).

#include <bit>
#include <chrono>
#include <initializer_list>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <catch2/catch.hpp>

#include "boptgmm/application/ports/run_events.h"
#include "boptgmm/application/ports/trial_store.h"
#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/gmm.h"

namespace boptgmm::testing {

/// Makes a fresh, empty store whose timestamps come from `clock`.
using TrialStoreFactory = std::function<std::unique_ptr<TrialStore>(const Clock& clock)>;

namespace contract {

inline bool SameBits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

inline bool SameBits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  for (Eigen::Index r = 0; r < a.rows(); ++r) {
    for (Eigen::Index c = 0; c < a.cols(); ++c) {
      if (!SameBits(a(r, c), b(r, c))) return false;
    }
  }
  return true;
}

inline bool SameBits(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  if (a.size() != b.size()) return false;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    if (!SameBits(a(i), b(i))) return false;
  }
  return true;
}

inline bool SameGmm(const Gmm& a, const Gmm& b) {
  if (a.num_components() != b.num_components() || a.state_dim() != b.state_dim()) return false;
  if (!SameBits(a.weights(), b.weights())) return false;
  for (int k = 0; k < a.num_components(); ++k) {
    if (!SameBits(a.means()[k], b.means()[k])) return false;
    if (!SameBits(a.covariances()[k], b.covariances()[k])) return false;
  }
  return a.joint_positive_definite() == b.joint_positive_definite();
}

inline bool SameDefinition(const RunDefinition& a, const RunDefinition& b) {
  return a.name == b.name && a.seed == b.seed && a.kind == b.kind &&
         a.configuration == b.configuration && a.base_policy.has_value() &&
         b.base_policy.has_value() && SameGmm(*a.base_policy, *b.base_policy) &&
         a.software_version == b.software_version && a.created_utc == b.created_utc;
}

inline bool SameRun(const RunRecord& a, const RunRecord& b) {
  return SameDefinition(a.definition, b.definition) && a.status == b.status &&
         SameBits(a.wall_seconds, b.wall_seconds) && a.status_message == b.status_message &&
         a.updated_utc == b.updated_utc;
}

inline bool SameTrial(const TrialRecord& a, const TrialRecord& b) {
  return a.number == b.number && SameBits(a.update, b.update) && a.status == b.status &&
         a.episodes == b.episodes && a.successes == b.successes && SameBits(a.cost, b.cost) &&
         a.message == b.message;
}

inline bool SameEvaluation(const EvaluationRecord& a, const EvaluationRecord& b) {
  return a.number == b.number && a.trial == b.trial && SameBits(a.update, b.update) &&
         a.training_episodes == b.training_episodes && a.episodes == b.episodes &&
         a.successes == b.successes && a.status == b.status;
}

inline bool SameEpisode(const EpisodeRecord& a, const EpisodeRecord& b) {
  return a.set == b.set && a.owner == b.owner && a.index == b.index && a.seed == b.seed &&
         a.reason == b.reason && a.steps == b.steps &&
         SameBits(a.final_progress, b.final_progress) &&
         SameBits(a.measured_progress, b.measured_progress) &&
         SameBits(a.duration_seconds, b.duration_seconds) && a.message == b.message &&
         SameBits(a.positions, b.positions);
}

inline bool SameHistory(const RunHistory& a, const RunHistory& b) {
  if (!SameRun(a.run, b.run) || a.trials.size() != b.trials.size() ||
      a.evaluations.size() != b.evaluations.size() || a.episodes.size() != b.episodes.size() ||
      a.aborted.size() != b.aborted.size()) {
    return false;
  }
  for (std::size_t i = 0; i < a.aborted.size(); ++i) {
    if (!SameEpisode(a.aborted[i], b.aborted[i])) return false;
  }
  for (std::size_t i = 0; i < a.trials.size(); ++i) {
    if (!SameTrial(a.trials[i], b.trials[i])) return false;
  }
  for (std::size_t i = 0; i < a.evaluations.size(); ++i) {
    if (!SameEvaluation(a.evaluations[i], b.evaluations[i])) return false;
  }
  for (std::size_t i = 0; i < a.episodes.size(); ++i) {
    if (!SameEpisode(a.episodes[i], b.episodes[i])) return false;
  }
  return true;
}

/// A 2-component mixture over [s, ṡ] with |S| = 3 whose entries are not
/// short binary fractions, so a lossy encoding shows. `indefinite` makes the
/// joint covariance of component 1 indefinite (kRegression), which a store
/// must keep as such.
inline Gmm MakePolicy(bool indefinite = false) {
  const int d = 6;
  Eigen::VectorXd weights(2);
  weights << 1.0 / 3.0, 2.0 / 3.0;
  std::vector<Eigen::VectorXd> means;
  std::vector<Eigen::MatrixXd> covariances;
  for (int k = 0; k < 2; ++k) {
    Eigen::VectorXd mean(d);
    for (int i = 0; i < d; ++i) mean(i) = 0.1 * (k + 1) - 1.0 / (7.0 + i) + 1e-300 * i;
    Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(d, d);
    for (int i = 0; i < 3; ++i) {
      cov(i, i) = 0.04 + 1.0 / 3.0 * 1e-3 * i;
      const double cross = (indefinite && k == 1) ? 0.5 : -0.004 / 3.0;
      cov(i, 3 + i) = cov(3 + i, i) = cross;
      cov(3 + i, 3 + i) = 0.01 + 1e-5 / 7.0;
    }
    means.push_back(mean);
    covariances.push_back(cov);
  }
  return Gmm(weights, means, covariances, 3, CovarianceRequirement::kRegression);
}

inline RunDefinition MakeRun(const std::string& name, std::uint64_t seed = 42) {
  return RunDefinition{
      .name = name,
      .seed = seed,
      .kind = "bopt",
      .configuration = {{"task", "door"},
                        {"budget", "600"},
                        {"sigma", "0.10000000000000001"},
                        {"empty", ""},
                        {"unicode", "ṡ in m/s; quotes ' \" and\nnewline"}},
      .base_policy = MakePolicy(),
      .software_version = "0.1.0",
      .created_utc = "2026-12-14T07:00:00Z",
  };
}

inline Eigen::VectorXd Vector(std::initializer_list<double> values) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (const double x : values) v(i++) = x;
  return v;
}

/// Entries that a text or float encoding tends to lose: -0, a subnormal, the
/// largest double, thirds.
inline Eigen::VectorXd AwkwardVector() {
  return Vector({-0.0, std::numeric_limits<double>::denorm_min(),
                 std::numeric_limits<double>::max(), 1.0 / 3.0, -2.0 / 3.0});
}

inline TrialRecord MakeTrial(int number, Eigen::VectorXd update, int episodes = 4) {
  return TrialRecord{.number = number,
                     .update = std::move(update),
                     .status = TrialStatus::kPending,
                     .episodes = episodes,
                     .successes = 0,
                     .cost = std::numeric_limits<double>::quiet_NaN(),
                     .message = ""};
}

inline EpisodeRecord MakeEpisode(EpisodeSet set, int owner, int index, std::uint64_t seed) {
  Eigen::MatrixXd positions(3, 3);
  positions << 0.1, 0.2, 1.0 / 3.0, -0.0, 1e-310, -4.5, 7.0 / 9.0, 1e300, 0.0;
  return EpisodeRecord{.set = set,
                       .owner = owner,
                       .index = index,
                       .seed = seed,
                       .reason = index % 2 == 0 ? EpisodeStatus::kSuccess : EpisodeStatus::kHorizon,
                       .steps = 100 + index,
                       .final_progress = 1.0 / (3.0 + index),
                       // Not measured, -0.0 and an awkward value, in turn.
                       .measured_progress = index % 3 == 0   ? std::numeric_limits<double>::quiet_NaN()
                                            : index % 3 == 1 ? -0.0
                                                             : 1.0 / (5.0 + index),
                       .duration_seconds = 0.1 + 1.0 / 7.0,
                       .message = index % 2 == 0 ? "" : "ran out of time",
                       .positions = index % 2 == 0 ? positions : Eigen::MatrixXd()};
}

/// The clock the contract gives a store: its wall time is a fixed, unusual
/// one, so a store that reads the system time instead shows.
class ContractClock final : public Clock {
 public:
  ContractClock() = default;
  static constexpr const char* kUtc = "2031-02-03T04:05:06Z";

 private:
  std::chrono::duration<double> DoMonotonic() const override {
    return std::chrono::duration<double>(0.0);
  }
  std::string DoUtcTimestamp() const override { return kUtc; }
};

/// Runs `call`, requires it to throw InvalidArgument whose message contains
/// every one of `parts` (the method, the record, the offending value).
template <typename Call>
void RequireRefusal(std::initializer_list<std::string> parts, Call&& call) {
  try {
    call();
    FAIL("expected InvalidArgument, nothing thrown");
  } catch (const InvalidArgument& e) {
    INFO("message: " << e.what());
    for (const std::string& part : parts) {
      INFO("expected part: " << part);
      CHECK(std::string(e.what()).find(part) != std::string::npos);
    }
  }
}

/// A pending deep evaluation of `episodes` episodes, of the base policy
/// (trial -1) unless `trial` says otherwise.
inline EvaluationRecord MakeEvaluation(int number, int episodes = 2, int trial = -1) {
  EvaluationRecord evaluation;
  evaluation.number = number;
  evaluation.trial = trial;
  evaluation.episodes = episodes;
  return evaluation;
}

/// MakeEvaluation(number) changed by `change`.
template <typename Change>
EvaluationRecord ChangedEvaluation(int number, Change&& change) {
  EvaluationRecord evaluation = MakeEvaluation(number);
  change(evaluation);
  return evaluation;
}

/// Runs `call`, requires it to throw TrialStoreError of `kind`, and checks the
/// message names the store and, when given, the run.
template <typename Call>
void RequireStoreError(TrialStore& store, TrialStoreError::Kind kind, const std::string& run,
                       Call&& call) {
  try {
    call();
    FAIL("expected TrialStoreError kind " << static_cast<int>(kind) << ", nothing thrown");
  } catch (const TrialStoreError& e) {
    INFO("message: " << e.what());
    CHECK(static_cast<int>(e.kind()) == static_cast<int>(kind));
    CHECK(std::string(e.what()).find(store.Describe()) != std::string::npos);
    if (!run.empty()) CHECK(std::string(e.what()).find("'" + run + "'") != std::string::npos);
  }
}

}  // namespace contract

/// The TrialStore contract; call inside a TEST_CASE (see the file comment).
inline void CheckTrialStoreContract(const TrialStoreFactory& make_store) {
  using namespace contract;
  using Kind = TrialStoreError::Kind;
  const ContractClock clock;
  const std::unique_ptr<TrialStore> owned = make_store(clock);
  REQUIRE(owned != nullptr);
  TrialStore& store = *owned;
  constexpr std::uint64_t kTopSeed = std::numeric_limits<std::uint64_t>::max();
  constexpr std::uint64_t kHighSeed = std::uint64_t{1} << 63;

  SECTION("an empty store has no runs") {
    CHECK(store.ListRuns().empty());
    CHECK_FALSE(store.FindRun("absent").has_value());
    CHECK_FALSE(store.IsRunLocked("absent"));
    CHECK_FALSE(store.Describe().empty());
    RequireStoreError(store, Kind::kNotFound, "absent", [&] { store.LoadHistory("absent"); });
    RequireStoreError(store, Kind::kNotFound, "absent", [&] { store.LockRun("absent"); });
    RequireStoreError(store, Kind::kNotFound, "absent",
                      [&] { store.SetRunStatus("absent", RunStatus::kFinished, 1.0, ""); });
    RequireStoreError(store, Kind::kNotFound, "absent",
                      [&] { store.AddTrial("absent", MakeTrial(0, Eigen::VectorXd())); });
  }

  SECTION("runs round-trip bit-exactly and list in creation order") {
    RunDefinition b = MakeRun("b-run", kTopSeed);
    b.base_policy = MakePolicy(/*indefinite=*/true);
    b.kind = "online-gmm";
    store.CreateRun(b);
    store.CreateRun(MakeRun("a.run", kHighSeed));
    store.CreateRun(MakeRun("c_run", 0));
    const std::vector<RunRecord> runs = store.ListRuns();
    REQUIRE(runs.size() == 3);
    CHECK(runs[0].definition.name == "b-run");
    CHECK(runs[1].definition.name == "a.run");
    CHECK(runs[2].definition.name == "c_run");
    CHECK(SameDefinition(runs[0].definition, b));
    CHECK(runs[0].definition.seed == kTopSeed);
    CHECK(runs[1].definition.seed == kHighSeed);
    CHECK_FALSE(runs[0].definition.base_policy->joint_positive_definite());
    CHECK(runs[1].definition.base_policy->joint_positive_definite());
    CHECK(runs[0].status == RunStatus::kRunning);
    CHECK(runs[0].wall_seconds == 0.0);
    CHECK(runs[0].status_message.empty());
    CHECK(runs[0].updated_utc == b.created_utc);
    const std::optional<RunRecord> found = store.FindRun("a.run");
    REQUIRE(found.has_value());
    CHECK(SameRun(*found, runs[1]));
    CHECK(SameDefinition(found->definition, MakeRun("a.run", kHighSeed)));
  }

  SECTION("a taken name, an invalid name or an empty configuration is refused") {
    store.CreateRun(MakeRun("run", 1));
    RequireStoreError(store, Kind::kExists, "run", [&] { store.CreateRun(MakeRun("run", 2)); });
    CHECK_THROWS_AS(store.CreateRun(MakeRun("")), InvalidArgument);
    CHECK_THROWS_AS(store.CreateRun(MakeRun("has space")), InvalidArgument);
    CHECK_THROWS_AS(store.CreateRun(MakeRun(std::string(65, 'x'))), InvalidArgument);
    RunDefinition empty = MakeRun("empty-config");
    empty.configuration.clear();
    CHECK_THROWS_AS(store.CreateRun(empty), InvalidArgument);
    RunDefinition repeated = MakeRun("repeated-key");
    repeated.configuration.push_back({"task", "drawer"});
    CHECK_THROWS_AS(store.CreateRun(repeated), InvalidArgument);
    RunDefinition no_policy = MakeRun("no-policy");
    no_policy.base_policy.reset();
    CHECK_THROWS_AS(store.CreateRun(no_policy), InvalidArgument);
    const std::vector<RunRecord> runs = store.ListRuns();
    REQUIRE(runs.size() == 1);
    CHECK(runs[0].definition.seed == 1);
  }

  SECTION("trials round-trip bit-exactly, NaN cost included, in number order") {
    store.CreateRun(MakeRun("run"));
    const TrialRecord t1 = MakeTrial(1, AwkwardVector(), 5);
    const TrialRecord t0 = MakeTrial(0, Eigen::VectorXd(), 3);
    TrialRecord t2 = MakeTrial(2, Vector({9.0}), 4);
    t2.status = TrialStatus::kInvalid;
    t2.cost = 1.0;
    t2.message = "component 1 covariance is not positive definite";
    store.AddTrial("run", t1);
    store.AddTrial("run", t0);
    store.AddTrial("run", t2);
    const RunHistory history = store.LoadHistory("run");
    REQUIRE(history.trials.size() == 3);
    CHECK(SameTrial(history.trials[0], t0));
    CHECK(SameTrial(history.trials[1], t1));
    CHECK(SameTrial(history.trials[2], t2));
    CHECK(std::isnan(history.trials[1].cost));
    CHECK(history.trials[0].update.size() == 0);
    CHECK(std::signbit(history.trials[1].update(0)));

    store.CompleteTrial("run", 1, 3, -0.6);
    const TrialRecord done = store.LoadHistory("run").trials[1];
    CHECK(done.status == TrialStatus::kComplete);
    CHECK(done.successes == 3);
    CHECK(SameBits(done.cost, -0.6));
    CHECK(SameBits(done.update, AwkwardVector()));
  }

  SECTION("trial errors name the run and change nothing") {
    store.CreateRun(MakeRun("run"));
    store.AddTrial("run", MakeTrial(0, Vector({0.5}), 2));
    const RunHistory before = store.LoadHistory("run");
    RequireStoreError(store, Kind::kExists, "run",
                      [&] { store.AddTrial("run", MakeTrial(0, Vector({0.7}), 2)); });
    RequireStoreError(store, Kind::kNotFound, "run", [&] { store.CompleteTrial("run", 5, 1, 0.0); });
    RequireStoreError(store, Kind::kNotFound, "other",
                      [&] { store.CompleteTrial("other", 0, 1, 0.0); });
    CHECK_THROWS_AS(store.CompleteTrial("run", 0, 3, 0.0), InvalidArgument);
    CHECK_THROWS_AS(store.CompleteTrial("run", 0, -1, 0.0), InvalidArgument);
    CHECK_THROWS_AS(
        store.CompleteTrial("run", 0, 1, -std::numeric_limits<double>::infinity()),
        InvalidArgument);
    CHECK_THROWS_AS(
        store.CompleteTrial("run", 0, 1, std::numeric_limits<double>::infinity()),
        InvalidArgument);
    CHECK_THROWS_AS(store.AddTrial("run", MakeTrial(-1, Vector({0.5}))), InvalidArgument);
    CHECK(SameHistory(store.LoadHistory("run"), before));
  }

  SECTION("evaluations round-trip and complete") {
    store.CreateRun(MakeRun("run"));
    const EvaluationRecord base{.number = 0,
                                .trial = -1,
                                .update = Eigen::VectorXd(),
                                .training_episodes = 0,
                                .episodes = 20,
                                .successes = 0,
                                .status = EvaluationStatus::kPending};
    const EvaluationRecord incumbent{.number = 1,
                                     .trial = 7,
                                     .update = AwkwardVector(),
                                     .training_episodes = 32,
                                     .episodes = 20,
                                     .successes = 0,
                                     .status = EvaluationStatus::kPending};
    store.AddEvaluation("run", incumbent);
    store.AddEvaluation("run", base);
    RunHistory history = store.LoadHistory("run");
    REQUIRE(history.evaluations.size() == 2);
    CHECK(SameEvaluation(history.evaluations[0], base));
    CHECK(SameEvaluation(history.evaluations[1], incumbent));

    store.CompleteEvaluation("run", 1, 17);
    history = store.LoadHistory("run");
    CHECK(history.evaluations[1].status == EvaluationStatus::kComplete);
    CHECK(history.evaluations[1].successes == 17);
    CHECK(SameBits(history.evaluations[1].update, AwkwardVector()));
    CHECK(history.evaluations[0].status == EvaluationStatus::kPending);

    const RunHistory before = store.LoadHistory("run");
    RequireStoreError(store, Kind::kExists, "run", [&] { store.AddEvaluation("run", base); });
    RequireStoreError(store, Kind::kNotFound, "run",
                      [&] { store.CompleteEvaluation("run", 9, 1); });
    CHECK_THROWS_AS(store.CompleteEvaluation("run", 0, 21), InvalidArgument);
    CHECK(SameHistory(store.LoadHistory("run"), before));
  }

  SECTION("episodes round-trip bit-exactly and load ordered by (set, owner, index)") {
    store.CreateRun(MakeRun("run"));
    store.AddTrial("run", MakeTrial(0, Vector({0.1}), 3));
    store.AddTrial("run", MakeTrial(1, Vector({0.2}), 3));
    store.AddEvaluation("run", EvaluationRecord{.number = 0,
                                                .trial = -1,
                                                .update = Eigen::VectorXd(),
                                                .training_episodes = 0,
                                                .episodes = 2,
                                                .successes = 0,
                                                .status = EvaluationStatus::kPending});
    const std::vector<EpisodeRecord> in_order = {
        MakeEpisode(EpisodeSet::kTraining, 0, 0, kTopSeed),
        MakeEpisode(EpisodeSet::kTraining, 0, 1, kHighSeed),
        MakeEpisode(EpisodeSet::kTraining, 0, 2, 3),
        MakeEpisode(EpisodeSet::kTraining, 1, 0, 4),
        MakeEpisode(EpisodeSet::kTraining, 1, 1, kHighSeed + 1),
        MakeEpisode(EpisodeSet::kEvaluation, 0, 0, 6),
        MakeEpisode(EpisodeSet::kEvaluation, 0, 1, 7),
    };
    for (const int i : {5, 3, 0, 6, 2, 4, 1}) {
      store.AddEpisode("run", in_order[static_cast<std::size_t>(i)]);
    }
    const RunHistory history = store.LoadHistory("run");
    REQUIRE(history.episodes.size() == in_order.size());
    for (std::size_t i = 0; i < in_order.size(); ++i) {
      INFO("episode " << i);
      CHECK(SameEpisode(history.episodes[i], in_order[i]));
    }
    CHECK(history.episodes[0].seed == kTopSeed);
    CHECK(history.episodes[0].positions.rows() == 3);
    CHECK(history.episodes[0].positions.cols() == 3);
    CHECK(history.episodes[1].positions.size() == 0);
    CHECK(history.episodes[1].message == "ran out of time");
    CHECK(std::isnan(history.episodes[0].measured_progress));  // not measured
    CHECK(std::signbit(history.episodes[1].measured_progress));
    CHECK(SameBits(history.episodes[2].measured_progress, 1.0 / 7.0));
  }

  SECTION("an episode without its owner, or repeated, is refused and changes nothing") {
    store.CreateRun(MakeRun("run"));
    store.AddTrial("run", MakeTrial(0, Vector({0.1}), 2));
    store.AddEpisode("run", MakeEpisode(EpisodeSet::kTraining, 0, 0, 1));
    const RunHistory before = store.LoadHistory("run");
    RequireStoreError(store, Kind::kExists, "run", [&] {
      store.AddEpisode("run", MakeEpisode(EpisodeSet::kTraining, 0, 0, 99));
    });
    RequireStoreError(store, Kind::kNotFound, "run", [&] {
      store.AddEpisode("run", MakeEpisode(EpisodeSet::kTraining, 1, 0, 1));
    });
    // Evaluation 0 does not exist even though trial 0 does: sets are distinct.
    RequireStoreError(store, Kind::kNotFound, "run", [&] {
      store.AddEpisode("run", MakeEpisode(EpisodeSet::kEvaluation, 0, 0, 1));
    });
    RequireStoreError(store, Kind::kNotFound, "nope", [&] {
      store.AddEpisode("nope", MakeEpisode(EpisodeSet::kTraining, 0, 1, 1));
    });
    CHECK_THROWS_AS(store.AddEpisode("run", MakeEpisode(EpisodeSet::kTraining, 0, 2, 1)),
                    InvalidArgument);
    CHECK_THROWS_AS(store.AddEpisode("run", MakeEpisode(EpisodeSet::kTraining, 0, -1, 1)),
                    InvalidArgument);
    CHECK(SameHistory(store.LoadHistory("run"), before));
  }

  SECTION("aborted attempts round-trip in the order stored, apart from the episodes") {
    store.CreateRun(MakeRun("run"));
    store.AddTrial("run", MakeTrial(0, Vector({0.1}), 2));
    store.AddEvaluation("run", EvaluationRecord{.number = 0,
                                                .trial = -1,
                                                .update = Eigen::VectorXd(),
                                                .training_episodes = 0,
                                                .episodes = 2,
                                                .successes = 0,
                                                .status = EvaluationStatus::kPending});
    const auto attempt = [](EpisodeSet set, int owner, int index, std::uint64_t seed,
                            double progress, const std::string& why) {
      EpisodeRecord record = MakeEpisode(set, owner, index, seed);
      record.reason = EpisodeStatus::kAborted;
      record.positions = Eigen::MatrixXd();
      record.final_progress = progress;
      record.measured_progress = progress / 3.0;
      record.message = why;
      return record;
    };
    const std::vector<EpisodeRecord> attempts = {
        attempt(EpisodeSet::kTraining, 0, 1, kTopSeed, 0.125, "robot lost: no state for 0.15 s"),
        attempt(EpisodeSet::kEvaluation, 0, 0, 6, std::numeric_limits<double>::quiet_NaN(),
                "halted"),
        attempt(EpisodeSet::kTraining, 0, 1, kTopSeed, -0.0, "fault: joint limit"),
    };
    for (const EpisodeRecord& record : attempts) store.AddAbortedEpisode("run", record);
    store.AddEpisode("run", MakeEpisode(EpisodeSet::kTraining, 0, 1, kTopSeed));
    const RunHistory history = store.LoadHistory("run");
    CHECK(history.episodes.size() == 1);
    REQUIRE(history.aborted.size() == attempts.size());
    for (std::size_t i = 0; i < attempts.size(); ++i) {
      INFO("attempt " << i);
      CHECK(SameEpisode(history.aborted[i], attempts[i]));
    }
    CHECK(std::isnan(history.aborted[1].final_progress));
    CHECK(std::signbit(history.aborted[2].final_progress));
    CHECK(SameBits(history.aborted[0].measured_progress, 0.125 / 3.0));
    CHECK(std::isnan(history.aborted[1].measured_progress));  // NaN = not measured
    CHECK(std::signbit(history.aborted[2].measured_progress));

    // After the episode's result, an attempt is refused; so is a counted
    // reason, positions, and an attempt without its owner.
    const RunHistory before = store.LoadHistory("run");
    CHECK_THROWS_AS(store.AddAbortedEpisode("run", attempts[0]), InvalidArgument);
    EpisodeRecord counted = attempts[1];
    counted.reason = EpisodeStatus::kHorizon;
    RequireRefusal({"AddAbortedEpisode", "horizon"},
                   [&] { store.AddAbortedEpisode("run", counted); });
    EpisodeRecord with_positions = attempts[1];
    with_positions.positions = Eigen::MatrixXd::Zero(2, 3);
    RequireRefusal({"AddAbortedEpisode", "positions"},
                   [&] { store.AddAbortedEpisode("run", with_positions); });
    EpisodeRecord infinite = attempts[1];
    infinite.measured_progress = -std::numeric_limits<double>::infinity();
    RequireRefusal({"AddAbortedEpisode", "measured_progress = -inf"},
                   [&] { store.AddAbortedEpisode("run", infinite); });
    EpisodeRecord beyond = attempts[1];
    beyond.index = 2;
    CHECK_THROWS_AS(store.AddAbortedEpisode("run", beyond), InvalidArgument);
    EpisodeRecord orphan = attempts[1];
    orphan.owner = 4;
    RequireStoreError(store, Kind::kNotFound, "run",
                      [&] { store.AddAbortedEpisode("run", orphan); });
    // A counted episode is never taken as an abort.
    RequireRefusal({"AddEpisode", "aborted"}, [&] {
      EpisodeRecord aborted = MakeEpisode(EpisodeSet::kTraining, 0, 0, 1);
      aborted.reason = EpisodeStatus::kAborted;
      store.AddEpisode("run", aborted);
    });
    CHECK(SameHistory(store.LoadHistory("run"), before));
  }

  SECTION("runs are independent") {
    store.CreateRun(MakeRun("one"));
    store.CreateRun(MakeRun("two"));
    store.AddTrial("one", MakeTrial(0, Vector({1.0}), 1));
    store.AddTrial("two", MakeTrial(0, Vector({2.0}), 1));
    store.AddEpisode("two", MakeEpisode(EpisodeSet::kTraining, 0, 0, 5));
    CHECK(store.LoadHistory("one").episodes.empty());
    CHECK(store.LoadHistory("two").episodes.size() == 1);
    CHECK(store.LoadHistory("one").trials[0].update(0) == 1.0);
    CHECK(store.LoadHistory("two").trials[0].update(0) == 2.0);
  }

  SECTION("a run lock refuses a second holder until its handle is destroyed") {
    store.CreateRun(MakeRun("run"));
    store.CreateRun(MakeRun("other"));
    CHECK_FALSE(store.IsRunLocked("run"));
    {
      const std::unique_ptr<RunLock> lock = store.LockRun("run");
      REQUIRE(lock != nullptr);
      CHECK(store.IsRunLocked("run"));
      CHECK_FALSE(store.IsRunLocked("other"));
      RequireStoreError(store, Kind::kLocked, "run", [&] { store.LockRun("run"); });
      // The lock guards writers, not the data: the holder writes freely.
      store.AddTrial("run", MakeTrial(0, Vector({0.1}), 1));
      const std::unique_ptr<RunLock> other = store.LockRun("other");
      CHECK(store.IsRunLocked("other"));
    }
    CHECK_FALSE(store.IsRunLocked("run"));
    CHECK_FALSE(store.IsRunLocked("other"));
    const std::unique_ptr<RunLock> again = store.LockRun("run");
    CHECK(store.IsRunLocked("run"));
  }

  SECTION("SetRunStatus round-trips") {
    store.CreateRun(MakeRun("run"));
    store.SetRunStatus("run", RunStatus::kInterrupted, 1.0 / 3.0 + 3600.0,
                       "interrupted by the user");
    std::optional<RunRecord> run = store.FindRun("run");
    REQUIRE(run.has_value());
    CHECK(run->status == RunStatus::kInterrupted);
    CHECK(SameBits(run->wall_seconds, 1.0 / 3.0 + 3600.0));
    CHECK(run->status_message == "interrupted by the user");
    CHECK(run->updated_utc.size() == std::string("2026-12-14T07:00:00Z").size());
    CHECK(run->updated_utc.back() == 'Z');
    CHECK(SameDefinition(run->definition, MakeRun("run")));

    store.SetRunStatus("run", RunStatus::kFinished, 7200.5, "");
    run = store.FindRun("run");
    CHECK(run->status == RunStatus::kFinished);
    CHECK(run->wall_seconds == 7200.5);
    CHECK(run->status_message.empty());
    CHECK(SameRun(store.LoadHistory("run").run, *run));
    CHECK_THROWS_AS(
        store.SetRunStatus("run", RunStatus::kRunning, -1.0, ""), InvalidArgument);
    CHECK(SameRun(*store.FindRun("run"), *run));
  }

  SECTION("SetRunStatus stamps the store's clock, never the system time") {
    store.CreateRun(MakeRun("run"));
    CHECK(store.FindRun("run")->updated_utc == MakeRun("run").created_utc);
    store.SetRunStatus("run", RunStatus::kInterrupted, 1.0, "");
    CHECK(store.FindRun("run")->updated_utc == ContractClock::kUtc);
    CHECK(store.LoadHistory("run").run.updated_utc == ContractClock::kUtc);
  }

  SECTION("every episode end reason round-trips as the enum") {
    store.CreateRun(MakeRun("run"));
    store.AddTrial("run", MakeTrial(0, Vector({0.1}), 4));
    const EpisodeStatus reasons[] = {EpisodeStatus::kSuccess, EpisodeStatus::kHorizon,
                                     EpisodeStatus::kLeftWorkspace,
                                     EpisodeStatus::kSimulationError};
    for (int i = 0; i < 4; ++i) {
      EpisodeRecord episode = MakeEpisode(EpisodeSet::kTraining, 0, i, 10 + i);
      episode.reason = reasons[i];
      store.AddEpisode("run", episode);
    }
    const RunHistory history = store.LoadHistory("run");
    REQUIRE(history.episodes.size() == 4);
    for (int i = 0; i < 4; ++i) {
      CHECK(history.episodes[static_cast<std::size_t>(i)].reason == reasons[i]);
      CHECK(history.episodes[static_cast<std::size_t>(i)].success() == (i == 0));
    }
  }

  SECTION("a trial's cost is NaN until it is complete") {
    CHECK(std::isnan(TrialRecord{}.cost));
    store.CreateRun(MakeRun("run"));
    TrialRecord trial;
    trial.number = 0;
    trial.episodes = 2;
    store.AddTrial("run", trial);
    CHECK(std::isnan(store.LoadHistory("run").trials[0].cost));
    store.CompleteTrial("run", 0, 1, 0.5);
    CHECK(store.LoadHistory("run").trials[0].cost == 0.5);
    // A trial told as failed (no episode counted) stays NaN when complete,
    // and so does a rejected update's.
    trial.number = 1;
    store.AddTrial("run", trial);
    store.CompleteTrial("run", 1, 0, std::numeric_limits<double>::quiet_NaN());
    TrialRecord rejected = MakeTrial(2, Vector({7.0}), 0);
    rejected.status = TrialStatus::kInvalid;
    store.AddTrial("run", rejected);
    const RunHistory history = store.LoadHistory("run");
    CHECK(history.trials[1].status == TrialStatus::kComplete);
    CHECK(std::isnan(history.trials[1].cost));
    CHECK(history.trials[2].status == TrialStatus::kInvalid);
    CHECK(std::isnan(history.trials[2].cost));
  }

  SECTION("every method checks its arguments, names the offending value, changes nothing") {
    store.CreateRun(MakeRun("run"));
    store.AddTrial("run", MakeTrial(0, Vector({0.5}), 2));
    store.AddTrial("run", MakeTrial(1, Vector({0.25}), 2));
    store.CompleteTrial("run", 1, 1, 0.5);
    store.AddEvaluation("run", MakeEvaluation(0, 2));
    store.AddEvaluation("run", MakeEvaluation(1, 2, 1));
    store.CompleteEvaluation("run", 1, 2);
    store.AddEpisode("run", MakeEpisode(EpisodeSet::kTraining, 0, 0, 1));
    const RunHistory before = store.LoadHistory("run");
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();

    for (const std::string& bad : {std::string(), std::string("has space"),
                                   std::string(65, 'x'), std::string("a/b")}) {
      INFO("run name '" << bad << "'");
      const std::string quoted = "'" + bad + "'";
      RequireRefusal({"TrialStore::FindRun", quoted}, [&] { store.FindRun(bad); });
      RequireRefusal({"TrialStore::IsRunLocked", quoted}, [&] { store.IsRunLocked(bad); });
      RequireRefusal({"TrialStore::LoadHistory", quoted}, [&] { store.LoadHistory(bad); });
      RequireRefusal({"TrialStore::LockRun", quoted}, [&] { store.LockRun(bad); });
      RequireRefusal({"TrialStore::CreateRun", quoted}, [&] { store.CreateRun(MakeRun(bad)); });
      RequireRefusal({"TrialStore::SetRunStatus", quoted},
                     [&] { store.SetRunStatus(bad, RunStatus::kFinished, 1.0, ""); });
      RequireRefusal({"TrialStore::AddTrial", quoted},
                     [&] { store.AddTrial(bad, MakeTrial(5, Vector({0.5}))); });
      RequireRefusal({"TrialStore::CompleteTrial", quoted},
                     [&] { store.CompleteTrial(bad, 0, 1, 0.5); });
      RequireRefusal({"TrialStore::AddEvaluation", quoted},
                     [&] { store.AddEvaluation(bad, MakeEvaluation(5)); });
      RequireRefusal({"TrialStore::CompleteEvaluation", quoted},
                     [&] { store.CompleteEvaluation(bad, 0, 1); });
      RequireRefusal({"TrialStore::AddEpisode", quoted}, [&] {
        store.AddEpisode(bad, MakeEpisode(EpisodeSet::kTraining, 0, 1, 1));
      });
    }

    RunDefinition no_kind = MakeRun("no-kind");
    no_kind.kind.clear();
    RequireRefusal({"CreateRun", "'no-kind'", "kind"}, [&] { store.CreateRun(no_kind); });
    RunDefinition repeated = MakeRun("repeated");
    repeated.configuration.push_back({"budget", "1"});
    RequireRefusal({"CreateRun", "repeats key 'budget'"}, [&] { store.CreateRun(repeated); });

    RequireRefusal({"SetRunStatus", "status 7"},
                   [&] { store.SetRunStatus("run", static_cast<RunStatus>(7), 1.0, ""); });
    for (const double wall : {-1.0, nan, inf}) {
      RequireRefusal({"SetRunStatus", "wall_seconds"},
                     [&] { store.SetRunStatus("run", RunStatus::kFinished, wall, ""); });
    }

    RequireRefusal({"AddTrial", "trial -1", "number = -1"},
                   [&] { store.AddTrial("run", MakeTrial(-1, Vector({0.5}))); });
    RequireRefusal({"AddTrial", "trial 5", "episodes = -3"},
                   [&] { store.AddTrial("run", MakeTrial(5, Vector({0.5}), -3)); });
    TrialRecord early = MakeTrial(5, Vector({0.5}));
    early.successes = 1;
    RequireRefusal({"AddTrial", "successes = 1"}, [&] { store.AddTrial("run", early); });
    TrialRecord costed = MakeTrial(5, Vector({0.5}));
    costed.cost = 0.0;
    RequireRefusal({"AddTrial", "cost is NaN, not 0"}, [&] { store.AddTrial("run", costed); });
    TrialRecord invalid = MakeTrial(5, Vector({0.5}));
    invalid.status = TrialStatus::kInvalid;
    invalid.cost = inf;
    RequireRefusal({"AddTrial", "invalid trial's cost", "inf"},
                   [&] { store.AddTrial("run", invalid); });
    TrialRecord complete = MakeTrial(5, Vector({0.5}));
    complete.status = TrialStatus::kComplete;
    RequireRefusal({"AddTrial", "neither pending nor invalid"},
                   [&] { store.AddTrial("run", complete); });
    for (const double entry : {nan, inf, -inf}) {
      RequireRefusal({"AddTrial", "update(1)", "not finite"},
                     [&] { store.AddTrial("run", MakeTrial(5, Vector({0.5, entry}))); });
    }

    RequireRefusal({"CompleteTrial", "trial -2", "number = -2"},
                   [&] { store.CompleteTrial("run", -2, 0, 0.5); });
    RequireRefusal({"CompleteTrial", "trial 0", "successes = -1"},
                   [&] { store.CompleteTrial("run", 0, -1, 0.5); });
    RequireRefusal({"CompleteTrial", "trial 0", "successes = 3 exceeds its 2 episodes"},
                   [&] { store.CompleteTrial("run", 0, 3, 0.5); });
    for (const double cost : {inf, -inf}) {
      RequireRefusal({"CompleteTrial", "trial 0", "cost = "},
                     [&] { store.CompleteTrial("run", 0, 1, cost); });
    }
    RequireRefusal({"CompleteTrial", "trial 0", "cost = nan with successes = 1"},
                   [&] { store.CompleteTrial("run", 0, 1, nan); });
    RequireRefusal({"CompleteTrial", "trial 1", "is complete, not pending"},
                   [&] { store.CompleteTrial("run", 1, 1, 0.5); });

    RequireRefusal({"AddEvaluation", "evaluation -1", "number = -1"},
                   [&] { store.AddEvaluation("run", MakeEvaluation(-1)); });
    RequireRefusal({"AddEvaluation", "evaluation 5", "episodes = -1"}, [&] {
      store.AddEvaluation("run", MakeEvaluation(5, -1));
    });
    RequireRefusal({"AddEvaluation", "training_episodes = -4"}, [&] {
      store.AddEvaluation("run", ChangedEvaluation(5, [](EvaluationRecord& e) { e.training_episodes = -4; }));
    });
    RequireRefusal({"AddEvaluation", "trial = -2"},
                   [&] { store.AddEvaluation("run", MakeEvaluation(5, 2, -2)); });
    RequireRefusal({"AddEvaluation", "not pending"}, [&] {
      store.AddEvaluation(
          "run", ChangedEvaluation(5, [](EvaluationRecord& e) { e.status = EvaluationStatus::kComplete; }));
    });
    RequireRefusal({"AddEvaluation", "successes = 2"}, [&] {
      store.AddEvaluation("run", ChangedEvaluation(5, [](EvaluationRecord& e) { e.successes = 2; }));
    });
    RequireRefusal({"AddEvaluation", "update(0)", "not finite"}, [&] {
      store.AddEvaluation("run", ChangedEvaluation(5, [&](EvaluationRecord& e) { e.update = Vector({nan}); }));
    });

    RequireRefusal({"CompleteEvaluation", "evaluation -1", "number = -1"},
                   [&] { store.CompleteEvaluation("run", -1, 0); });
    RequireRefusal({"CompleteEvaluation", "evaluation 0", "successes = -5"},
                   [&] { store.CompleteEvaluation("run", 0, -5); });
    RequireRefusal({"CompleteEvaluation", "evaluation 0", "successes = 3 exceeds its 2"},
                   [&] { store.CompleteEvaluation("run", 0, 3); });
    RequireRefusal({"CompleteEvaluation", "evaluation 1", "is complete, not pending"},
                   [&] { store.CompleteEvaluation("run", 1, 1); });

    const auto episode = [](auto&& change) {
      EpisodeRecord e = MakeEpisode(EpisodeSet::kTraining, 0, 1, 1);
      change(e);
      return e;
    };
    RequireRefusal({"AddEpisode", "set 5"}, [&] {
      store.AddEpisode("run", episode([](EpisodeRecord& e) { e.set = static_cast<EpisodeSet>(5); }));
    });
    RequireRefusal({"AddEpisode", "owner = -1"}, [&] {
      store.AddEpisode("run", episode([](EpisodeRecord& e) { e.owner = -1; }));
    });
    RequireRefusal({"AddEpisode", "trial 0 episode -1", "index = -1"}, [&] {
      store.AddEpisode("run", episode([](EpisodeRecord& e) { e.index = -1; }));
    });
    RequireRefusal({"AddEpisode", "trial 0 episode 2", "below the 2 episodes planned"}, [&] {
      store.AddEpisode("run", episode([](EpisodeRecord& e) { e.index = 2; }));
    });
    RequireRefusal({"AddEpisode", "steps = -7"}, [&] {
      store.AddEpisode("run", episode([](EpisodeRecord& e) { e.steps = -7; }));
    });
    for (const int reason : {static_cast<int>(EpisodeStatus::kRunning), 9}) {
      RequireRefusal({"AddEpisode", "reason " + std::to_string(reason), "not an end reason"}, [&] {
        store.AddEpisode("run", episode([&](EpisodeRecord& e) {
          e.reason = static_cast<EpisodeStatus>(reason);
        }));
      });
    }
    for (const double progress : {nan, inf}) {
      RequireRefusal({"AddEpisode", "final_progress"}, [&] {
        store.AddEpisode("run", episode([&](EpisodeRecord& e) { e.final_progress = progress; }));
      });
    }
    RequireRefusal({"AddEpisode", "measured_progress = inf", "NaN means not measured"}, [&] {
      store.AddEpisode("run", episode([&](EpisodeRecord& e) { e.measured_progress = inf; }));
    });
    for (const double duration : {-0.5, nan, inf}) {
      RequireRefusal({"AddEpisode", "duration_seconds"}, [&] {
        store.AddEpisode("run",
                         episode([&](EpisodeRecord& e) { e.duration_seconds = duration; }));
      });
    }
    RequireRefusal({"AddEpisode", "2 x 2, not N x 3"}, [&] {
      store.AddEpisode("run", episode([](EpisodeRecord& e) {
        e.positions = Eigen::MatrixXd::Zero(2, 2);
      }));
    });
    RequireRefusal({"AddEpisode", "positions(1, 2)", "not finite"}, [&] {
      store.AddEpisode("run", episode([&](EpisodeRecord& e) {
        e.positions = Eigen::MatrixXd::Zero(2, 3);
        e.positions(1, 2) = nan;
      }));
    });

    CHECK(SameHistory(store.LoadHistory("run"), before));
    CHECK(store.ListRuns().size() == 1);
  }
}

}  // namespace boptgmm::testing
