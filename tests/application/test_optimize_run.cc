// The optimise/resume use-case against the fakes: what a run stores, that
// interrupted and crashed runs resume bit-identically, and what is refused.

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "boptgmm/application/episodes.h"
#include "boptgmm/application/optimize_run.h"
#include "boptgmm/domain/bits.h"
#include "boptgmm/domain/optimizer/optimizer.h"
#include "boptgmm/domain/optimizer/search_space.h"
#include "boptgmm/domain/random.h"
#include "boptgmm/domain/update_space.h"
#include "boptgmm/infrastructure/thread_pool_executor.h"
#include "fake_environment.h"
#include "reach_task.h"
#include "fake_trial_store.h"
#include "support/run_history_checks.h"

namespace boptgmm {
namespace {

using testing::InMemoryTrialStore;
using testing::ReachPolicy;
using testing::ReachTask;
using testing::RequireSameOutcomes;

class SystemlessClock final : public Clock {
 private:
  std::chrono::duration<double> DoMonotonic() const override {
    return std::chrono::duration<double>(ticks_.fetch_add(1) * 1e-3);
  }
  std::string DoUtcTimestamp() const override { return "2026-12-14T08:00:00Z"; }
  mutable std::atomic<long> ticks_{0};
};

// Requests a stop once `after` episodes have been stored in this call.
class StopAfterEpisodes final : public StopRequest, public ProgressSink {
 public:
  explicit StopAfterEpisodes(int after) : after_(after) {}
  int episodes = 0;
  int trials = 0;
  int evaluations = 0;
  std::vector<std::string> messages;

 private:
  bool DoRequested() const noexcept override { return after_ >= 0 && episodes >= after_; }
  void DoReport(const RunProgress& progress) noexcept override {
    if (progress.event == RunEvent::kEpisode) ++episodes;
    if (progress.event == RunEvent::kTrial) ++trials;
    if (progress.event == RunEvent::kEvaluation) ++evaluations;
    if (!progress.message.empty()) messages.push_back(progress.message);
  }
  int after_;
};

// Forwards to a store and throws kIo on the `crash_at`-th mutating call, as
// a process killed in the middle of a write would leave things (0: never);
// `tamper` edits every history it loads, as a store written by another
// build (or damaged) would hold.
class CrashingStore final : public TrialStore {
 public:
  CrashingStore(TrialStore& inner, int crash_at,
                std::function<void(RunHistory&)> tamper = nullptr)
      : inner_(inner), crash_at_(crash_at), tamper_(std::move(tamper)) {}

 private:
  void Write() {
    if (++writes_ == crash_at_ && crash_at_ > 0) throw TrialStoreError(TrialStoreError::Kind::kIo, "crash");
  }
  void DoCreateRun(const RunDefinition& run) override { Write(), inner_.CreateRun(run); }
  std::optional<RunRecord> DoFindRun(const std::string& name) override {
    return inner_.FindRun(name);
  }
  std::vector<RunRecord> DoListRuns() override { return inner_.ListRuns(); }
  std::unique_ptr<RunLock> DoLockRun(const std::string& name) override {
    return inner_.LockRun(name);
  }
  bool DoIsRunLocked(const std::string& name) override { return inner_.IsRunLocked(name); }
  void DoSetRunStatus(const std::string& name, RunStatus status, double wall,
                      const std::string& message) override {
    // Status writes after the crash point would be the dead process's: skip.
    if (crash_at_ > 0 && writes_ >= crash_at_) return;
    Write(), inner_.SetRunStatus(name, status, wall, message);
  }
  void DoAddTrial(const std::string& run, const TrialRecord& trial) override {
    Write(), inner_.AddTrial(run, trial);
  }
  void DoCompleteTrial(const std::string& run, int number, int successes, double cost) override {
    Write(), inner_.CompleteTrial(run, number, successes, cost);
  }
  void DoAddEvaluation(const std::string& run, const EvaluationRecord& evaluation) override {
    Write(), inner_.AddEvaluation(run, evaluation);
  }
  void DoCompleteEvaluation(const std::string& run, int number, int successes) override {
    Write(), inner_.CompleteEvaluation(run, number, successes);
  }
  void DoAddEpisode(const std::string& run, const EpisodeRecord& episode) override {
    Write(), inner_.AddEpisode(run, episode);
  }
  void DoAddAbortedEpisode(const std::string& run, const EpisodeRecord& episode) override {
    Write(), inner_.AddAbortedEpisode(run, episode);
  }
  RunHistory DoLoadHistory(const std::string& run) override {
    RunHistory history = inner_.LoadHistory(run);
    if (tamper_) tamper_(history);
    return history;
  }
  std::string DoDescribe() const override { return "crashing store"; }

  TrialStore& inner_;
  int crash_at_;
  std::function<void(RunHistory&)> tamper_;
  int writes_ = 0;
};

OptimizeRequest SmallRequest(OptimizationMethod method = OptimizationMethod::kBayesian) {
  OptimizeRequest request;
  request.run = "reach-1";
  request.settings.method = method;
  request.settings.task = "reach";
  request.settings.update.operators = UpdateOperators::Parse("means");
  request.settings.training_episodes = 48;
  request.settings.episodes_per_trial = 4;
  request.settings.deep_eval_episodes = 10;
  request.settings.online_eval_interval = 4;
  request.settings.refit_em.num_components = 2;
  request.settings.seed = 11;
  request.base_policy = ReachPolicy();
  request.extra = {{"base", "hand-made reach policy"}};
  request.software_version = "test";
  if (method == OptimizationMethod::kOnlineGmm) {
    // Two straight demonstrations along x at 10 Hz.
    for (const double y : {-0.05, 0.05}) {
      Demonstration demo;
      demo.times = Eigen::VectorXd::LinSpaced(30, 0.0, 2.9);
      demo.positions.resize(30, 3);
      for (int i = 0; i < 30; ++i) demo.positions.row(i) << 1.02 - 1.02 * std::exp(-0.08 * i), y, 0.0;
      request.demonstrations.push_back(demo);
    }
  }
  return request;
}

// The reach task, except that episodes with one of `failing` seeds end in
// a simulation error at their first step (a diverged simulation, a device
// fault: not the policy's doing).
class FailingSeedsEnvironment final : public Environment {
 public:
  FailingSeedsEnvironment(std::unique_ptr<Environment> inner, const std::set<std::uint64_t>& failing)
      : inner_(std::move(inner)), failing_(failing) {}

 private:
  Observation DoReset(std::uint64_t seed) override {
    failing_now_ = failing_.count(seed) > 0;
    return inner_->Reset(seed);
  }
  StepResult DoStep(const Eigen::Vector3d& v) noexcept override {
    if (failing_now_) return {Observation{}, EpisodeStatus::kSimulationError};
    return inner_->Step(v);
  }
  std::string DoFailureMessage() const override {
    return failing_now_ ? "injected fault" : inner_->FailureMessage();
  }
  const EnvironmentInfo& DoInfo() const override { return inner_->info(); }

  std::unique_ptr<Environment> inner_;
  const std::set<std::uint64_t>& failing_;
  bool failing_now_ = false;
};

class ReachFactory final : public EnvironmentFactory {
 public:
  std::set<std::uint64_t> failing;

 private:
  std::unique_ptr<Environment> DoCreate() const override {
    return std::make_unique<FailingSeedsEnvironment>(inner_.Create(), failing);
  }
  const EnvironmentInfo& DoInfo() const override { return inner_.info(); }

  testing::PointMassFactory inner_{ReachTask()};
};

struct Harness {
  explicit Harness(TrialStore& store, int workers = 1, int stop_after = -1)
      : executor(workers), stop(stop_after),
        run(OptimizePorts{store, factory, executor, clock, stop, stop}) {}
  ReachFactory factory;
  ThreadPoolExecutor executor;
  SystemlessClock clock;
  StopAfterEpisodes stop;
  OptimizeRun run;
};

RunHistory Uninterrupted(const OptimizeRequest& request, int workers = 1) {
  InMemoryTrialStore store;
  Harness harness(store, workers);
  const OptimizeSummary outcome = harness.run.Run(request);
  REQUIRE(outcome.ending == RunEnding::kFinished);
  return store.LoadHistory(request.run);
}

TEST_CASE("a run stores the base evaluation, every trial and every episode",
          "[application][optimize]") {
  InMemoryTrialStore store;
  Harness harness(store);
  const OptimizeRequest request = SmallRequest();
  const OptimizeSummary outcome = harness.run.Run(request);

  CHECK(outcome.ending == RunEnding::kFinished);
  CHECK_FALSE(outcome.resumed);
  CHECK(outcome.trials == 12);
  CHECK(outcome.training_episodes == 48);
  const RunHistory history = store.LoadHistory("reach-1");
  CHECK(history.run.status == RunStatus::kFinished);
  CHECK(history.run.definition.kind == "bopt");
  REQUIRE(history.trials.size() == 12);
  for (const TrialRecord& trial : history.trials) {
    CHECK(trial.status == TrialStatus::kComplete);
    CHECK(trial.episodes == 4);
    CHECK(trial.update.size() == 6);  // means: 2 components × 3
    CHECK(trial.cost == Approx(1.0 - trial.successes / 4.0));
  }
  // Trial 0 is the default point: the base policy itself.
  CHECK(history.trials[0].update.isZero());
  // The base deep evaluation runs first, on the held-out seeds.
  REQUIRE_FALSE(history.evaluations.empty());
  const EvaluationRecord& base = history.evaluations[0];
  CHECK(base.trial == -1);
  CHECK(base.training_episodes == 0);
  CHECK(base.status == EvaluationStatus::kComplete);
  CHECK(outcome.base->successes == base.successes);
  int training = 0, evaluation = 0;
  for (const EpisodeRecord& episode : history.episodes) {
    if (episode.set == EpisodeSet::kTraining) {
      ++training;
      CHECK(episode.seed == TrainingEpisodeSeed(11, episode.owner, episode.index));
    } else {
      ++evaluation;
      CHECK(episode.seed == HeldOutEpisodeSeed(11, episode.index));
    }
  }
  CHECK(training == 48);
  CHECK(evaluation == 10 * static_cast<int>(history.evaluations.size()));
  // Incumbent evaluations follow the trials that moved the recommendation,
  // at the training-episode count of that moment.
  for (std::size_t i = 1; i < history.evaluations.size(); ++i) {
    CHECK(history.evaluations[i].training_episodes == 4 * (history.evaluations[i].trial + 1));
    CHECK(history.evaluations[i].update.size() == 6);
  }
  CHECK(harness.stop.trials == 12);
  CHECK(harness.stop.episodes == training + evaluation);
}

TEST_CASE("the optimiser improves the reach policy's held-out success", "[application][optimize]") {
  OptimizeRequest request = SmallRequest();
  request.settings.training_episodes = 160;
  request.settings.deep_eval_episodes = 40;
  InMemoryTrialStore store;
  Harness harness(store, 2);
  const OptimizeSummary outcome = harness.run.Run(request);
  REQUIRE(outcome.base);
  REQUIRE(outcome.incumbent);
  const double base = outcome.base->successes / 40.0;
  const double incumbent = outcome.incumbent->successes / 40.0;
  INFO("base " << base << ", incumbent " << incumbent);
  CHECK(base < 0.7);
  CHECK(incumbent >= base + 0.2);
}

TEST_CASE("results do not depend on the number of workers", "[application][optimize]") {
  const OptimizeRequest request = SmallRequest();
  RequireSameOutcomes(Uninterrupted(request, 1), Uninterrupted(request, 3));
}

TEST_CASE("a run interrupted after any episode resumes bit-identically",
          "[application][optimize][resume]") {
  const OptimizeRequest request = SmallRequest();
  const RunHistory reference = Uninterrupted(request);
  const int total = static_cast<int>(reference.episodes.size());
  // At most one episode beyond the stop point is stored (two workers), so the
  // run cannot finish before total - 1.
  for (const int stop_after : {1, 3, 10, 11, 13, 27, 40, total - 2}) {
    INFO("stop after " << stop_after << " episodes");
    InMemoryTrialStore store;
    {
      Harness first(store, 2, stop_after);
      const OptimizeSummary outcome = first.run.Run(request);
      CHECK(outcome.ending == RunEnding::kInterrupted);
      CHECK(store.FindRun("reach-1")->status == RunStatus::kInterrupted);
      // Two workers may each finish the episode they had started.
      CHECK(store.episode_count("reach-1") >= stop_after);
      CHECK(store.episode_count("reach-1") <= stop_after + 1);
    }
    const int stored = store.episode_count("reach-1");
    Harness second(store, 1);
    const OptimizeSummary resumed = second.run.Resume("reach-1");
    CHECK(resumed.ending == RunEnding::kFinished);
    CHECK(resumed.resumed);
    // Only the missing episodes ran.
    CHECK(resumed.episodes_run == total - stored);
    RequireSameOutcomes(reference, store.LoadHistory("reach-1"));
  }
}

TEST_CASE("a run that crashed at any write resumes bit-identically",
          "[application][optimize][resume]") {
  const OptimizeRequest request = SmallRequest();
  const RunHistory reference = Uninterrupted(request);
  for (const int crash_at : {1, 2, 3, 5, 14, 15, 16, 17, 30, 61, 62, 90}) {
    INFO("crash at write " << crash_at);
    InMemoryTrialStore store;
    {
      CrashingStore crashing(store, crash_at);
      Harness first(crashing);
      CHECK_THROWS_AS(first.run.Run(request), TrialStoreError);
    }
    Harness second(store);
    // The same command again continues the run (or starts it, if the crash
    // came before it was created).
    const OptimizeSummary outcome = second.run.Run(request);
    CHECK(outcome.ending == RunEnding::kFinished);
    RequireSameOutcomes(reference, store.LoadHistory("reach-1"));
  }
}

TEST_CASE("a stored episode is never run again", "[application][optimize][resume]") {
  const OptimizeRequest request = SmallRequest();
  InMemoryTrialStore store;
  int first_run = 0;
  {
    Harness first(store, 1, 25);
    first_run = first.run.Run(request).episodes_run;
  }
  Harness second(store);
  const OptimizeSummary outcome = second.run.Resume("reach-1");
  const int total = static_cast<int>(store.LoadHistory("reach-1").episodes.size());
  CHECK(first_run == 25);
  CHECK(outcome.episodes_run == total - 25);
}

TEST_CASE("resuming a finished run does nothing", "[application][optimize][resume]") {
  InMemoryTrialStore store;
  const OptimizeRequest request = SmallRequest();
  {
    Harness first(store);
    first.run.Run(request);
  }
  const int writes = store.committed_writes();
  Harness second(store);
  const OptimizeSummary outcome = second.run.Resume("reach-1");
  CHECK(outcome.ending == RunEnding::kAlreadyFinished);
  CHECK(outcome.episodes_run == 0);
  CHECK(outcome.trials == 12);
  CHECK(outcome.training_episodes == 48);
  CHECK(store.committed_writes() == writes);
  CHECK(second.run.Run(request).ending == RunEnding::kAlreadyFinished);
}

TEST_CASE("a run with another configuration is refused with the difference",
          "[application][optimize][resume]") {
  InMemoryTrialStore store;
  {
    Harness first(store, 1, 5);
    first.run.Run(SmallRequest());
  }
  const int writes = store.committed_writes();
  OptimizeRequest changed = SmallRequest();
  changed.settings.episodes_per_trial = 8;
  changed.settings.update.mean_bound = 0.02;
  Harness second(store);
  try {
    second.run.Run(changed);
    FAIL("no error");
  } catch (const RunMismatchError& error) {
    const std::string message = error.what();
    CHECK_THAT(message, Catch::Contains("eval_episodes: stored '4', requested '8'"));
    CHECK_THAT(message, Catch::Contains("update.mean_bound: stored '0.05', requested '0.02'"));
  }
  OptimizeRequest other_base = SmallRequest();
  other_base.base_policy = Gmm(Eigen::Vector2d(0.4, 0.6), other_base.base_policy->means(),
                               other_base.base_policy->covariances(), 3);
  CHECK_THROWS_WITH(second.run.Run(other_base), Catch::Contains("base policy"));
  CHECK(store.committed_writes() == writes);
}

TEST_CASE("a second writer of the same run is refused", "[application][optimize]") {
  InMemoryTrialStore store;
  {
    Harness first(store, 1, 5);
    first.run.Run(SmallRequest());
  }
  store.foreign_locks.insert("reach-1");
  const int episodes = store.episode_count("reach-1");
  Harness second(store);
  try {
    second.run.Resume("reach-1");
    FAIL("no error");
  } catch (const TrialStoreError& error) {
    CHECK(error.kind() == TrialStoreError::Kind::kLocked);
  }
  CHECK(store.episode_count("reach-1") == episodes);
}

TEST_CASE("resuming an unknown run names the known ones", "[application][optimize]") {
  InMemoryTrialStore store;
  {
    Harness first(store, 1, 2);
    first.run.Run(SmallRequest());
  }
  Harness second(store);
  CHECK_THROWS_WITH(second.run.Resume("nope"), Catch::Contains("no run named 'nope'") &&
                                                   Catch::Contains("reach-1"));
}

TEST_CASE("a stop requested before a new run starts stores nothing", "[application][optimize]") {
  InMemoryTrialStore store;
  Harness harness(store, 1, 0);  // the stop is requested from the start
  const OptimizeSummary outcome = harness.run.Run(SmallRequest());
  CHECK(outcome.ending == RunEnding::kInterrupted);
  CHECK(outcome.episodes_run == 0);
  CHECK(store.ListRuns().empty());
  CHECK(store.committed_writes() == 0);
}

TEST_CASE("invalid settings store nothing", "[application][optimize]") {
  InMemoryTrialStore store;
  Harness harness(store);
  OptimizeRequest request = SmallRequest();
  request.settings.episodes_per_trial = 0;
  CHECK_THROWS_AS(harness.run.Run(request), InvalidArgument);
  request = SmallRequest();
  request.run = "bad name";
  CHECK_THROWS_AS(harness.run.Run(request), InvalidArgument);
  CHECK(store.ListRuns().empty());
}

TEST_CASE("a target stops the run once an incumbent reaches it", "[application][optimize]") {
  OptimizeRequest request = SmallRequest();
  request.settings.training_episodes = 400;
  request.settings.target_success = 0.7;
  InMemoryTrialStore store;
  Harness harness(store);
  const OptimizeSummary outcome = harness.run.Run(request);
  CHECK(outcome.ending == RunEnding::kFinished);
  CHECK(outcome.message == "target reached");
  REQUIRE(outcome.incumbent);
  CHECK(outcome.incumbent->successes >= 7);
  CHECK(outcome.training_episodes < 400);
}

TEST_CASE("the online-GMM baseline refits on successful rollouts and resumes",
          "[application][optimize][online]") {
  const OptimizeRequest request = SmallRequest(OptimizationMethod::kOnlineGmm);
  const RunHistory reference = Uninterrupted(request);
  CHECK(reference.run.definition.kind == "online-gmm");
  REQUIRE(reference.trials.size() == 12);
  // Deep evaluations: the base, then after every 4th batch.
  REQUIRE(reference.evaluations.size() == 4);
  CHECK(reference.evaluations[1].trial == 3);
  CHECK(reference.evaluations[3].trial == 11);
  int kept = 0;
  for (const EpisodeRecord& episode : reference.episodes) {
    if (episode.set != EpisodeSet::kTraining) {
      CHECK(episode.positions.size() == 0);
    } else if (episode.success()) {
      ++kept;
      CHECK(episode.positions.rows() == episode.steps + 1);
      CHECK(episode.positions.cols() == 3);
    } else {
      CHECK(episode.positions.size() == 0);
    }
  }
  CHECK(kept > 0);
  // The refitted model changes what later batches do.
  CHECK(reference.evaluations[3].successes != reference.evaluations[0].successes);

  InMemoryTrialStore store;
  {
    Harness first(store, 2, 21);
    CHECK(first.run.Run(request).ending == RunEnding::kInterrupted);
  }
  Harness second(store);
  CHECK(second.run.Resume("reach-1", request.demonstrations).ending == RunEnding::kFinished);
  RequireSameOutcomes(reference, store.LoadHistory("reach-1"));

  OptimizeRequest other = request;
  other.demonstrations.pop_back();
  InMemoryTrialStore fresh;
  {
    Harness first(fresh, 1, 3);
    first.run.Run(request);
  }
  Harness third(fresh);
  CHECK_THROWS_AS(third.run.Resume("reach-1", other.demonstrations), RunMismatchError);
}

TEST_CASE("settings round-trip through the stored configuration", "[application][optimize]") {
  OptimizeSettings settings;
  settings.method = OptimizationMethod::kOnlineGmm;
  settings.seed = 18446744073709551615ULL;
  settings.target_success = 0.85;
  settings.update.sigma = 0.123456789012345678;
  settings.update.block = CovarianceBlock::kState;
  settings.refit_em.reg_covar = 1e-3;
  settings.refit_rows.velocity_estimate = VelocityEstimate::kCentralDifference;
  const RunConfiguration configuration = ToConfiguration(settings, {{"demos", "a.csv"}});
  const OptimizeSettings back = SettingsFromConfiguration(configuration);
  CHECK(ToConfiguration(back, {{"demos", "a.csv"}}) == configuration);
  CHECK(back.seed == settings.seed);
  CHECK(back.update.sigma == settings.update.sigma);
  CHECK(*back.target_success == 0.85);
  CHECK(back.update.block == CovarianceBlock::kState);
  CHECK(ConfigurationValue(configuration, "demos") == std::optional<std::string>("a.csv"));
  CHECK_THROWS_WITH(ToConfiguration(settings, {{"seed", "1"}}), Catch::Contains("'seed'"));
  RunConfiguration broken = configuration;
  broken[2].second = "12x";
  CHECK_THROWS_WITH(SettingsFromConfiguration(broken), Catch::Contains("'seed' = '12x'"));
  CHECK(DescribeDifference(configuration, configuration).empty());
  CHECK(DescribeDifference(configuration, {}).find("method: stored 'online-gmm', requested "
                                                   "(absent)") != std::string::npos);
}

}  // namespace
}  // namespace boptgmm

namespace boptgmm {
namespace {

// Re-runs a stored deep evaluation with the rebuilt policy: the same seeds
// must give exactly the stored successes.
int Reevaluate(const RunHistory& history, int number, const OptimizeRequest& request) {
  testing::PointMassFactory factory{ReachTask()};
  SerialExecutor executor;
  const Gmm policy = PolicyOfEvaluation(history, number, request.demonstrations,
                                        factory.info().control_period);
  std::vector<std::uint64_t> seeds;
  for (int i = 0; i < request.settings.deep_eval_episodes; ++i) {
    seeds.push_back(HeldOutEpisodeSeed(request.settings.seed, i));
  }
  return EvaluatePolicy(GmrPolicy(policy), factory, seeds, executor).successes;
}

TEST_CASE("a stored incumbent's policy is rebuilt exactly", "[application][optimize]") {
  for (const auto method : {OptimizationMethod::kBayesian, OptimizationMethod::kOnlineGmm}) {
    INFO(ToString(method));
    OptimizeRequest request = SmallRequest(method);
    request.settings.training_episodes = 160;
    const RunHistory history = Uninterrupted(request);
    const int incumbent = IncumbentEvaluation(history);
    REQUIRE(incumbent >= 1);
    CHECK(incumbent == static_cast<int>(history.evaluations.size()) - 1);
    for (const EvaluationRecord& evaluation : history.evaluations) {
      INFO("evaluation " << evaluation.number);
      CHECK(Reevaluate(history, evaluation.number, request) == evaluation.successes);
    }
    CHECK_THROWS_WITH(PolicyOfEvaluation(history, 99, request.demonstrations,
                                         std::chrono::duration<double>(0.1)),
                      Catch::Contains("no deep evaluation 99"));
  }
}

}  // namespace
}  // namespace boptgmm

namespace boptgmm {
namespace {

// Stops a run after `episodes` episodes, then resumes it through a store
// that tampers with the loaded history; the resume must refuse with
// `expected` in its message, having run `new_episodes` (the ones before the
// refused step).
void RequireRefusedResume(const OptimizeRequest& request, int episodes,
                          const std::function<void(RunHistory&)>& tamper,
                          const std::string& expected, int new_episodes = 0) {
  InMemoryTrialStore store;
  {
    Harness first(store, 1, episodes);
    REQUIRE(first.run.Run(request).ending == RunEnding::kInterrupted);
  }
  const int stored = store.episode_count("reach-1");
  CrashingStore tampered(store, 0, tamper);
  Harness second(tampered);
  try {
    second.run.Resume("reach-1", request.demonstrations);
    FAIL("the tampered history was accepted");
  } catch (const RunMismatchError& error) {
    CHECK_THAT(error.what(), Catch::Contains(expected) &&
                                 Catch::Contains("cannot be continued bit-identically"));
  }
  CHECK(store.episode_count("reach-1") == stored + new_episodes);
  CHECK(store.FindRun("reach-1")->status == RunStatus::kInterrupted);
}

TEST_CASE("a resume refuses a stored history this build would not produce",
          "[application][optimize][resume]") {
  const OptimizeRequest bopt = SmallRequest();
  SECTION("a trial's update vector differs in one bit") {
    RequireRefusedResume(bopt, 30, [](RunHistory& h) {
      REQUIRE(h.trials.size() > 3);
      h.trials[3].update[1] = std::nextafter(h.trials[3].update[1], 1.0);
    }, "stored trial 3 has another update vector");
  }
  SECTION("an episode was run with another seed") {
    RequireRefusedResume(bopt, 30, [](RunHistory& h) {
      for (EpisodeRecord& episode : h.episodes) {
        if (episode.set == EpisodeSet::kTraining && episode.owner == 2 && episode.index == 1) {
          episode.seed ^= 1;
        }
      }
    }, "training episode 2/1 has seed");
  }
  SECTION("a held-out episode was run with another seed") {
    RequireRefusedResume(bopt, 30, [](RunHistory& h) {
      for (EpisodeRecord& episode : h.episodes) {
        if (episode.set == EpisodeSet::kEvaluation && episode.index == 4) episode.seed += 1;
      }
    }, "evaluation episode 0/4 has seed");
  }
  OptimizeRequest longer = SmallRequest();
  longer.settings.training_episodes = 160;
  SECTION("a deep evaluation is of another trial") {
    RequireRefusedResume(longer, 150, [](RunHistory& h) {
      REQUIRE(h.evaluations.size() > 1);
      h.evaluations[1].trial += 1;
    }, "stored evaluation 1 is of trial");
  }
  SECTION("a deep evaluation has another update") {
    RequireRefusedResume(longer, 150, [](RunHistory& h) {
      REQUIRE(h.evaluations.size() > 1);
      h.evaluations[1].update[0] = -h.evaluations[1].update[0] + 1e-3;
    }, "stored evaluation 1 is of trial");
  }
  SECTION("a stored trial lies past the end this build reaches") {
    // Every trial is stored; an extra one after the last means the writer
    // went on where this build stops (it must not be ignored).
    const int total = static_cast<int>(Uninterrupted(bopt).episodes.size());
    RequireRefusedResume(bopt, total - 2, [](RunHistory& h) {
      REQUIRE(h.trials.size() == 12);
      TrialRecord extra = h.trials.back();
      extra.number = 12;
      h.trials.push_back(extra);
    }, "stored trial 12 lies past the end this build reaches (12 trials)", 2);
  }
  SECTION("a valid trial is stored as invalid") {
    RequireRefusedResume(bopt, 30, [](RunHistory& h) {
      h.trials[2].status = TrialStatus::kInvalid;
    }, "stored trial 2 is invalid, this build finds it valid");
  }
  SECTION("an online-GMM batch ran another model") {
    const OptimizeRequest online = SmallRequest(OptimizationMethod::kOnlineGmm);
    RequireRefusedResume(online, 30, [](RunHistory& h) {
      REQUIRE(h.trials.size() > 1);
      h.trials[1].message = "model 0";
    }, "stored trial 1 ran model 0, this build runs model ");
  }
}

// A fingerprint of everything a run stores that a build decides: every
// trial, evaluation and episode field except wall times.
std::string HistoryFingerprint(const RunHistory& history) {
  Fnv1a hash;
  const auto add_int = [&](long long v) { hash.Add(&v, sizeof v); };
  for (const TrialRecord& t : history.trials) {
    add_int(t.number), add_int(static_cast<int>(t.status)), add_int(t.episodes),
        add_int(t.successes);
    hash.Add(t.update).Add(&t.cost, sizeof t.cost).Add(t.message.data(), t.message.size());
  }
  for (const EvaluationRecord& e : history.evaluations) {
    add_int(e.number), add_int(e.trial), add_int(e.training_episodes), add_int(e.episodes),
        add_int(e.successes), add_int(static_cast<int>(e.status));
    hash.Add(e.update);
  }
  for (const EpisodeRecord& e : history.episodes) {
    add_int(static_cast<int>(e.set)), add_int(e.owner), add_int(e.index),
        add_int(static_cast<long long>(e.seed)), add_int(static_cast<int>(e.reason)),
        add_int(e.steps);
    hash.Add(&e.final_progress, sizeof e.final_progress).Add(e.positions);
  }
  return hash.Hex();
}

TEST_CASE("the stored histories stay those of earlier builds", "[application][optimize]") {
  // Pinned values, computed with the build before the run-loop split
  // (45cd89a) by the same fields: a change to the optimiser, the run loop, the seeds or the
  // episode loop that changes any stored bit fails here, not only a
  // comparison of two runs of the same build.
  CHECK(HistoryFingerprint(Uninterrupted(SmallRequest())) == "d4e3a6c3e44c3215");
  CHECK(HistoryFingerprint(Uninterrupted(SmallRequest(OptimizationMethod::kOnlineGmm))) ==
        "5707a7011e974c00");
}

TEST_CASE("a trial's stored cost is what the optimiser was told",
          "[application][optimize]") {
  // Trial 2's episodes all end in a simulation error (no cost: told as
  // failed); half of trial 5's do (its cost counts the other half only).
  const OptimizeRequest request = SmallRequest();
  InMemoryTrialStore store;
  Harness harness(store);
  for (int i = 0; i < 4; ++i) harness.factory.failing.insert(TrainingEpisodeSeed(11, 2, i));
  for (int i = 0; i < 2; ++i) harness.factory.failing.insert(TrainingEpisodeSeed(11, 5, i));
  REQUIRE(harness.run.Run(request).ending == RunEnding::kFinished);
  const RunHistory history = store.LoadHistory("reach-1");
  REQUIRE(history.trials.size() == 12);
  CHECK(history.trials[2].status == TrialStatus::kComplete);
  CHECK(history.trials[2].successes == 0);
  CHECK(std::isnan(history.trials[2].cost));
  int successes5 = 0;
  for (const EpisodeRecord& episode : history.episodes) {
    if (episode.set == EpisodeSet::kTraining && episode.owner == 5 && episode.index >= 2) {
      successes5 += episode.success() ? 1 : 0;
    }
  }
  CHECK(history.trials[5].cost == 1.0 - successes5 / 2.0);

  // Replaying exactly the stored costs (NaN as failed) into a fresh optimiser
  // reproduces every next proposal: nothing was told that is not stored.
  const UpdateSpace space(*request.base_policy, request.settings.update);
  OptimizerOptions options;
  options.budget = request.settings.max_trials();
  options.strategy = request.settings.strategy;
  options.recommendation.cost_scale = 1.0;
  options.recommendation.episodes_per_trial = request.settings.episodes_per_trial;
  options.recommendation.confidence = request.settings.recommendation_confidence;
  options.recommendation.prior_strength = request.settings.recommendation_prior_strength;
  Optimizer replay(SearchSpace::FromUpdateSpace(space), options,
                   OptimizerSeed(request.settings.seed));
  for (std::size_t n = 0; n < history.trials.size(); ++n) {
    INFO("trial " << n);
    const Proposal next = replay.Ask();
    CHECK(BitEqual(next.x, history.trials[n].update));
    const double cost = history.trials[n].cost;
    if (std::isnan(cost)) replay.TellFailed(next.id);
    else replay.Tell(next.id, cost);
  }
}

TEST_CASE("a target the base policy already reaches ends the run at once",
          "[application][optimize]") {
  OptimizeRequest request = SmallRequest();
  request.settings.target_success = 0.1;
  InMemoryTrialStore store;
  Harness harness(store);
  const OptimizeSummary summary = harness.run.Run(request);
  REQUIRE(summary.base);
  REQUIRE(summary.base->successes >= 1);
  CHECK(summary.ending == RunEnding::kFinished);
  CHECK(summary.message == "target reached");
  CHECK(summary.trials == 0);
  CHECK(summary.training_episodes == 0);
  CHECK(summary.episodes_run == 10);
}

TEST_CASE("the summary's report states the outcome with intervals", "[application][optimize]") {
  OptimizeSummary summary;
  summary.run = "drawer-bopt-s0";
  summary.message = "training-episode budget spent";
  summary.trials = 62;
  summary.training_episodes = 496;
  summary.episodes_run = 596;
  summary.base = EvaluationRecord{.number = 0, .trial = -1, .update = {}, .training_episodes = 0,
                                  .episodes = 50, .successes = 31,
                                  .status = EvaluationStatus::kComplete};
  summary.wall_seconds = 4.8712;
  summary.call_seconds = 4.8712;
  summary.optimizer_seconds = 0.1234;
  const std::string report = summary.Report();
  CHECK_THAT(report, Catch::StartsWith("run drawer-bopt-s0: finished (training-episode budget "
                                       "spent)\n  trials 62, training episodes 496, episodes "
                                       "run now 596\n"));
  // 31/50 with its Wilson interval; no incumbent yet, so the base stands in.
  CHECK_THAT(report, Catch::Contains("  base policy  62 % (31/50, 95 % CI 48.2-74.1 %)\n"
                                     "  incumbent    62 % (31/50, 95 % CI 48.2-74.1 %)\n"));
  CHECK_THAT(report, Catch::Contains("bopt-gmm evaluate --seed " +
                                     std::to_string(HeldOutSeed(0)) + " --episodes 50\n"));
  CHECK_THAT(report, Catch::EndsWith("  wall time 4.871 s (this call 4.871 s, optimiser 0.123 s)\n"));
}

}  // namespace
}  // namespace boptgmm
