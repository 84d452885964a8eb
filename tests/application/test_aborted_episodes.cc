// Aborted episodes (a robot lost, halted or faulted) in the optimise/resume
// use-case, against the fakes: stored apart, never counted or told, run
// again with the same seed after the operator's answer, so that the history
// equals an uninterrupted run's; and the operator's other duties.

#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>

#include "boptgmm/application/optimize_run.h"
#include "boptgmm/application/optimize_settings.h"
#include "boptgmm/application/ports/cell_operator.h"
#include "boptgmm/domain/bits.h"
#include "boptgmm/domain/random.h"
#include "boptgmm/domain/update_space.h"
#include "boptgmm/infrastructure/thread_pool_executor.h"
#include "fake_environment.h"
#include "fake_success_sensor.h"
#include "reach_task.h"
#include "fake_trial_store.h"
#include "support/run_history_checks.h"

namespace boptgmm {
namespace {

using testing::InMemoryTrialStore;
using testing::ReachPolicy;
using testing::ReachTask;
using testing::RequireSameOutcomes;

constexpr std::uint64_t kRunSeed = 11;

OptimizeRequest SmallRequest() {
  OptimizeRequest request;
  request.run = "cell-run";
  request.settings.task = "reach";
  request.settings.update.operators = UpdateOperators::Parse("means");
  request.settings.training_episodes = 24;
  request.settings.episodes_per_trial = 4;
  request.settings.deep_eval_episodes = 8;
  request.settings.seed = kRunSeed;
  request.base_policy = ReachPolicy({0.5});
  request.software_version = "test";
  return request;
}

class StepClock final : public Clock {
 private:
  std::chrono::duration<double> DoMonotonic() const override {
    return std::chrono::duration<double>(ticks_.fetch_add(1) * 1e-3);
  }
  std::string DoUtcTimestamp() const override { return "2026-12-18T08:00:00Z"; }
  mutable std::atomic<long> ticks_{0};
};

// A stop request set from inside an episode (after `after_steps` steps of
// all environments together), as Ctrl-C during an episode on a robot.
class StopDuringEpisode final : public StopRequest {
 public:
  explicit StopDuringEpisode(long after_steps) : after_(after_steps) {}
  void Step() { steps_.fetch_add(1); }
  void RequestNow() { after_.store(0); }

 private:
  bool DoRequested() const noexcept override {
    const long after = after_.load();
    return after >= 0 && steps_.load() >= after;
  }
  std::atomic<long> after_;
  std::atomic<long> steps_{0};
};

// What the robot cells do, shared by their environments.
struct CellScript {
  std::mutex mutex;
  // Attempts of an episode seed still to be lost (after 3 steps).
  std::map<std::uint64_t, int> losses;
  // Resets of an episode seed still to be refused (a robot faulted).
  std::map<std::uint64_t, int> refusals;
  // Creates still to fail (the robot not there), and how many more to fail
  // once the next loss happened (the robot rebooting after it).
  int unavailable_creates = 0;
  int unavailable_after_loss = 0;
  int configured = 0;
  std::atomic<int> halts{0};
  StopDuringEpisode* stop = nullptr;
  // A reset of this seed waits for the robot, during which the user asks to
  // stop; it ends early only when halted (as a DDS reset wait does).
  std::uint64_t slow_reset_seed = 0;
  std::atomic<bool> halted_in_reset{false};

  bool TakeLoss(std::uint64_t seed) {
    if (!Take(losses, seed)) return false;
    const std::lock_guard<std::mutex> lock(mutex);
    unavailable_creates += unavailable_after_loss;
    unavailable_after_loss = 0;
    return true;
  }
  bool TakeRefusal(std::uint64_t seed) { return Take(refusals, seed); }
  bool TakeUnavailableCreate() {
    const std::lock_guard<std::mutex> lock(mutex);
    if (unavailable_creates == 0) return false;
    --unavailable_creates;
    return true;
  }

 private:
  bool Take(std::map<std::uint64_t, int>& counts, std::uint64_t seed) {
    const std::lock_guard<std::mutex> lock(mutex);
    auto it = counts.find(seed);
    if (it == counts.end() || it->second == 0) return false;
    --it->second;
    return true;
  }
};

// The reach task as a robot cell: it can lose its robot in mid-episode.
class CellEnvironment final : public Environment {
 public:
  CellEnvironment(std::unique_ptr<Environment> inner, CellScript& script, EnvironmentInfo info)
      : inner_(std::move(inner)), script_(script), info_(std::move(info)) {}

 private:
  void DoConfigure() override {
    const std::lock_guard<std::mutex> lock(script_.mutex);
    ++script_.configured;
  }
  void DoHalt() noexcept override {
    script_.halts.fetch_add(1);
    halted_.store(true);
  }
  Observation DoReset(std::uint64_t seed) override {
    halted_.store(false);
    if (seed == script_.slow_reset_seed && script_.stop != nullptr) {
      script_.stop->RequestNow();
      for (int i = 0; i < 200 && !halted_.load(); ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      if (halted_.load()) {
        script_.halted_in_reset.store(true);
        throw EnvironmentUnavailable("robot cell: stopped by Halt while waiting for the reset");
      }
    }
    if (script_.TakeRefusal(seed)) {
      throw EnvironmentUnavailable("robot refused the reset: fault: e-stop pressed");
    }
    losing_ = script_.TakeLoss(seed);
    steps_ = 0;
    return inner_->Reset(seed);
  }
  StepResult DoStep(const Eigen::Vector3d& v) noexcept override {
    if (script_.stop != nullptr) script_.stop->Step();
    StepResult result = inner_->Step(v);
    if (losing_ && ++steps_ >= 3) result.status = EpisodeStatus::kAborted;
    return result;
  }
  std::string DoFailureMessage() const override {
    return losing_ ? "robot lost: no state for 0.15 s" : inner_->FailureMessage();
  }
  const EnvironmentInfo& DoInfo() const override { return info_; }

  std::unique_ptr<Environment> inner_;
  CellScript& script_;
  EnvironmentInfo info_;
  bool losing_ = false;
  int steps_ = 0;
  std::atomic<bool> halted_{false};
};

class CellFactory final : public EnvironmentFactory {
 public:
  CellFactory(CellScript& script, bool halt_on_stop, bool scene_reset)
      : script_(script), info_(inner_.info()) {
    info_.halt_on_stop = halt_on_stop;
    info_.scene_reset_by_operator = scene_reset;
  }

 private:
  std::unique_ptr<Environment> DoCreate() const override {
    if (script_.TakeUnavailableCreate()) {
      throw EnvironmentUnavailable("no robot answered within 10 s");
    }
    return std::make_unique<CellEnvironment>(inner_.Create(), script_, info_);
  }
  int DoCells() const override { return 2; }
  std::string DoCellName(int cell) const override { return "cell " + std::to_string(cell % 2); }
  const EnvironmentInfo& DoInfo() const override { return info_; }

  testing::PointMassFactory inner_{ReachTask()};
  CellScript& script_;
  EnvironmentInfo info_;
};

// Answers from a script, and records what it was asked.
class ScriptedOperator final : public CellOperator {
 public:
  std::vector<OperatorDecision> abort_answers;  // in order; then kContinue
  std::vector<OperatorPrompt> aborts;
  int scene_resets = 0;
  int stop_scene_reset_at = -1;  // the scene reset that answers kStopRun

 private:
  OperatorDecision DoResetScene(const OperatorPrompt&) override {
    return scene_resets++ == stop_scene_reset_at ? OperatorDecision::kStopRun
                                                 : OperatorDecision::kContinue;
  }
  OperatorDecision DoEpisodeAborted(const OperatorPrompt& prompt) override {
    aborts.push_back(prompt);
    const std::size_t i = aborts.size() - 1;
    return i < abort_answers.size() ? abort_answers[i] : OperatorDecision::kContinue;
  }
};

class NullProgress final : public ProgressSink {
 public:
  std::vector<std::string> aborted_messages;

 private:
  void DoReport(const RunProgress& progress) noexcept override {
    if (progress.event == RunEvent::kEpisodeAborted) aborted_messages.push_back(progress.message);
  }
};

struct Cell {
  explicit Cell(TrialStore& store_in, int workers = 1, bool halt_on_stop = false,
                bool scene_reset = false, long stop_after_steps = -1)
      : store(store_in),
        factory(script, halt_on_stop, scene_reset),
        executor(workers),
        stop(stop_after_steps) {
    script.stop = &stop;
  }
  OptimizeSummary Run(const OptimizeRequest& request, CellOperator* person) {
    OptimizeRun run(OptimizePorts{.store = store,
                                  .environments = factory,
                                  .executor = executor,
                                  .clock = clock,
                                  .stop = stop,
                                  .progress = progress,
                                  .cell_operator = person,
                                  .sensors = sensors});
    return run.Run(request);
  }
  OptimizeSummary Resume(const std::string& name, CellOperator* person) {
    OptimizeRun run(OptimizePorts{.store = store,
                                  .environments = factory,
                                  .executor = executor,
                                  .clock = clock,
                                  .stop = stop,
                                  .progress = progress,
                                  .cell_operator = person,
                                  .sensors = sensors});
    return run.Resume(name, {});
  }
  TrialStore& store;
  // When set: the cells' success sensors.
  const SuccessSensorFactory* sensors = nullptr;
  CellScript script;
  CellFactory factory;
  ThreadPoolExecutor executor;
  StepClock clock;
  StopDuringEpisode stop;
  NullProgress progress;
};

RunHistory UninterruptedHistory() {
  InMemoryTrialStore store;
  Cell cell(store);
  ScriptedOperator person;
  REQUIRE(cell.Run(SmallRequest(), &person).ending == RunEnding::kFinished);
  CHECK(person.aborts.empty());
  return store.LoadHistory("cell-run");
}

TEST_CASE("aborted episodes are stored apart and run again, leaving an uninterrupted history",
          "[application][optimize][aborted]") {
  const RunHistory expected = UninterruptedHistory();
  REQUIRE(expected.aborted.empty());
  for (const int workers : {1, 2}) {
    INFO(workers << " workers");
    InMemoryTrialStore store;
    Cell cell(store, workers);
    // Trial 1's episode 2 is lost twice, base-evaluation episode 5 once.
    const std::uint64_t training = TrainingEpisodeSeed(kRunSeed, 1, 2);
    const std::uint64_t held_out = HeldOutEpisodeSeed(kRunSeed, 5);
    cell.script.losses = {{training, 2}, {held_out, 1}};
    ScriptedOperator person;
    const OptimizeSummary outcome = cell.Run(SmallRequest(), &person);

    CHECK(outcome.ending == RunEnding::kFinished);
    CHECK(outcome.episodes_aborted == 3);
    const RunHistory history = store.LoadHistory("cell-run");
    RequireSameOutcomes(history, expected);
    REQUIRE(history.aborted.size() == 3);
    int training_attempts = 0;
    for (const EpisodeRecord& attempt : history.aborted) {
      CHECK(attempt.reason == EpisodeStatus::kAborted);
      CHECK(attempt.steps == 3);
      CHECK(attempt.message == "robot lost: no state for 0.15 s");
      if (attempt.set == EpisodeSet::kTraining) {
        ++training_attempts;
        CHECK(attempt.owner == 1);
        CHECK(attempt.index == 2);
        CHECK(attempt.seed == training);
      } else {
        CHECK(attempt.owner == 0);
        CHECK(attempt.index == 5);
        CHECK(attempt.seed == held_out);
      }
    }
    CHECK(training_attempts == 2);
    // The operator was asked after each abort, naming the cell and episode;
    // each abort dropped its environment, so it was configured again.
    REQUIRE(person.aborts.size() == 3);
    CHECK(person.aborts[0].message == "robot lost: no state for 0.15 s");
    CHECK(person.aborts[0].task == "point-mass");
    CHECK(person.aborts[0].episode.find("episode 5") != std::string::npos);
    CHECK(person.aborts[0].cell.rfind("cell ", 0) == 0);
    // (Each worker that ran an episode configured its first one; which
    // workers run is the scheduler's choice.)
    CHECK(cell.script.configured >= 1 + 3);
    CHECK(cell.script.configured <= workers + 3);
    CHECK(cell.progress.aborted_messages.size() == 3);
    // The training budget counts only the episodes that counted.
    CHECK(outcome.training_episodes == 24);
  }
}

TEST_CASE("a robot not back yet after an abort is one more attempt, not the end of the run",
          "[application][optimize][aborted]") {
  const RunHistory expected = UninterruptedHistory();
  InMemoryTrialStore store;
  Cell cell(store);
  const std::uint64_t seed = TrainingEpisodeSeed(kRunSeed, 1, 0);
  // Its reset is refused twice (the robot faulted), then it is lost once,
  // and the reconnect after that fails once (the robot rebooting).
  cell.script.losses = {{seed, 1}};
  cell.script.refusals = {{seed, 2}};
  cell.script.unavailable_after_loss = 1;
  ScriptedOperator person;
  const OptimizeSummary outcome = cell.Run(SmallRequest(), &person);
  CHECK(outcome.ending == RunEnding::kFinished);
  RequireSameOutcomes(store.LoadHistory("cell-run"), expected);
  // One stored attempt (the loss); the refusals ran nothing and stored nothing.
  CHECK(store.LoadHistory("cell-run").aborted.size() == 1);
  REQUIRE(person.aborts.size() == 4);
  CHECK(person.aborts[0].message == "robot refused the reset: fault: e-stop pressed");
  CHECK(person.aborts[1].message == "robot refused the reset: fault: e-stop pressed");
  CHECK(person.aborts[2].message == "robot lost: no state for 0.15 s");
  CHECK(person.aborts[3].message == "no robot answered within 10 s");

  SECTION("a cell that never answered is a setup error") {
    InMemoryTrialStore other;
    Cell absent(other);
    absent.script.unavailable_creates = 1;
    CHECK_THROWS_WITH(absent.Run(SmallRequest(), &person),
                      Catch::Contains("no robot answered within 10 s"));
  }
  SECTION("without an operator it stops the run, resumable") {
    InMemoryTrialStore other;
    Cell alone(other);
    alone.script.refusals = {{TrainingEpisodeSeed(kRunSeed, 0, 1), 1}};
    const OptimizeSummary stopped = alone.Run(SmallRequest(), nullptr);
    CHECK(stopped.ending == RunEnding::kInterrupted);
    CHECK(stopped.message.find("the robot is not available (robot refused the reset") !=
          std::string::npos);
    CHECK(alone.Resume("cell-run", nullptr).ending == RunEnding::kFinished);
    RequireSameOutcomes(other.LoadHistory("cell-run"), expected);
  }
}

TEST_CASE("an operator who stops after an abort leaves a run that resumes exactly",
          "[application][optimize][aborted]") {
  const RunHistory expected = UninterruptedHistory();
  InMemoryTrialStore store;
  Cell cell(store);
  cell.script.losses = {{TrainingEpisodeSeed(kRunSeed, 2, 0), 1}};
  ScriptedOperator person;
  person.abort_answers = {OperatorDecision::kStopRun};
  const OptimizeSummary stopped = cell.Run(SmallRequest(), &person);
  CHECK(stopped.ending == RunEnding::kInterrupted);
  CHECK(stopped.message.find("stopped by the operator after training trial 2, episode 0") !=
        std::string::npos);
  CHECK(stopped.message.find("robot lost") != std::string::npos);
  CHECK(store.LoadHistory("cell-run").run.status == RunStatus::kInterrupted);

  ScriptedOperator later;
  const OptimizeSummary resumed = cell.Resume("cell-run", &later);
  CHECK(resumed.ending == RunEnding::kFinished);
  const RunHistory history = store.LoadHistory("cell-run");
  RequireSameOutcomes(history, expected);
  CHECK(history.aborted.size() == 1);
  CHECK(later.aborts.empty());
}

TEST_CASE("without an operator an abort stops the run, resumable",
          "[application][optimize][aborted]") {
  InMemoryTrialStore store;
  Cell cell(store);
  cell.script.losses = {{HeldOutEpisodeSeed(kRunSeed, 0), 1}};
  const OptimizeSummary stopped = cell.Run(SmallRequest(), nullptr);
  CHECK(stopped.ending == RunEnding::kInterrupted);
  CHECK(stopped.message.find("no operator was given") != std::string::npos);
  CHECK(cell.Resume("cell-run", nullptr).ending == RunEnding::kFinished);
  RequireSameOutcomes(store.LoadHistory("cell-run"), UninterruptedHistory());
}

TEST_CASE("a stop request halts a running episode on a cell that halts on stop",
          "[application][optimize][aborted]") {
  const RunHistory expected = UninterruptedHistory();
  for (const bool halt_on_stop : {true, false}) {
    INFO("halt_on_stop " << halt_on_stop);
    InMemoryTrialStore store;
    // The stop comes 5 steps into some episode.
    Cell cell(store, 1, halt_on_stop, false, 205);
    ScriptedOperator person;
    const OptimizeSummary stopped = cell.Run(SmallRequest(), &person);
    CHECK(stopped.ending == RunEnding::kInterrupted);
    const RunHistory partial = store.LoadHistory("cell-run");
    // Halted: the running episode ended as aborted and the robot was told to
    // stop; otherwise it ran to its end and counted.
    CHECK(partial.aborted.size() == (halt_on_stop ? 1u : 0u));
    // (The stop watch may halt again while the stop stands: at least once.)
    if (halt_on_stop) {
      CHECK(cell.script.halts.load() >= 1);
    } else {
      CHECK(cell.script.halts.load() == 0);
    }
    if (halt_on_stop) {
      CHECK(partial.aborted[0].message.find("halted") != std::string::npos);
    }
    CHECK(person.aborts.empty());  // a stop is not a fault: nobody is asked

    Cell again(store);
    CHECK(again.Resume("cell-run", &person).ending == RunEnding::kFinished);
    RequireSameOutcomes(store.LoadHistory("cell-run"), expected);
  }
}

TEST_CASE("a stop request during a reset's wait halts it at once on a cell that halts on stop",
          "[application][optimize][aborted]") {
  const RunHistory expected = UninterruptedHistory();
  InMemoryTrialStore store;
  Cell cell(store, 1, /*halt_on_stop=*/true);
  cell.script.slow_reset_seed = TrainingEpisodeSeed(kRunSeed, 2, 1);
  ScriptedOperator person;
  const OptimizeSummary stopped = cell.Run(SmallRequest(), &person);
  CHECK(stopped.ending == RunEnding::kInterrupted);
  CHECK(stopped.message == "interrupted by a stop request");
  CHECK(cell.script.halted_in_reset.load());
  // Nothing ran, so nothing was stored of that episode, and nobody was asked.
  const RunHistory partial = store.LoadHistory("cell-run");
  CHECK(partial.aborted.empty());
  CHECK(person.aborts.empty());
  Cell again(store);
  CHECK(again.Resume("cell-run", &person).ending == RunEnding::kFinished);
  RequireSameOutcomes(store.LoadHistory("cell-run"), expected);
}

TEST_CASE("a cell whose scene a person resets asks before every episode",
          "[application][optimize][aborted]") {
  InMemoryTrialStore store;
  Cell cell(store, 1, false, true);
  ScriptedOperator person;
  const OptimizeSummary outcome = cell.Run(SmallRequest(), &person);
  CHECK(outcome.ending == RunEnding::kFinished);
  CHECK(person.scene_resets == outcome.episodes_run);
  RequireSameOutcomes(store.LoadHistory("cell-run"), UninterruptedHistory());

  SECTION("and stops the run when the person says q") {
    InMemoryTrialStore other;
    Cell stopping(other, 1, false, true);
    ScriptedOperator quits;
    quits.stop_scene_reset_at = 10;
    const OptimizeSummary stopped = stopping.Run(SmallRequest(), &quits);
    CHECK(stopped.ending == RunEnding::kInterrupted);
    CHECK(stopped.episodes_run == 10);
    CHECK(stopped.message.find("stopped by the operator") != std::string::npos);
  }
  SECTION("and cannot run without an operator") {
    InMemoryTrialStore other;
    Cell nobody(other, 1, false, true);
    const OptimizeSummary stopped = nobody.Run(SmallRequest(), nullptr);
    CHECK(stopped.ending == RunEnding::kInterrupted);
    CHECK(stopped.episodes_run == 0);
    CHECK(stopped.message.find("needs a person to reset the scene") != std::string::npos);
  }
}

// --- Success sensors in the batch runner ---------------------------------

// The fake reads the point's x, as the environment does: threshold 1 m,
// grace 0.25 s (2.5 control periods of the reach task).
using testing::FakeSensorInfo;
using testing::FakeSensorScript;
using testing::FakeSuccessSensorFactory;

RunHistory SensedHistory() {
  InMemoryTrialStore store;
  Cell cell(store);
  const FakeSuccessSensorFactory sensors(FakeSensorInfo(1.0), {{}});
  cell.sensors = &sensors;
  ScriptedOperator person;
  REQUIRE(cell.Run(SmallRequest(), &person).ending == RunEnding::kFinished);
  CHECK(person.aborts.empty());
  return store.LoadHistory("cell-run");
}

TEST_CASE("a sensor that reads the joint judges as the environment and stores what it measured",
          "[application][optimize][aborted][sensor]") {
  const RunHistory plain = UninterruptedHistory();
  const RunHistory sensed = SensedHistory();
  REQUIRE(sensed.episodes.size() == plain.episodes.size());
  for (std::size_t i = 0; i < sensed.episodes.size(); ++i) {
    INFO("episode " << i);
    CHECK(sensed.episodes[i].reason == plain.episodes[i].reason);
    CHECK(sensed.episodes[i].steps == plain.episodes[i].steps);
    CHECK(BitEqual(sensed.episodes[i].final_progress, plain.episodes[i].final_progress));
    CHECK(std::isnan(plain.episodes[i].measured_progress));
    CHECK(BitEqual(sensed.episodes[i].measured_progress, sensed.episodes[i].final_progress));
  }
  REQUIRE(sensed.trials.size() == plain.trials.size());
  for (std::size_t i = 0; i < sensed.trials.size(); ++i) {
    CHECK(sensed.trials[i].successes == plain.trials[i].successes);
  }
}

TEST_CASE("an attempt the sensor aborts is stored with its measurement and run again",
          "[application][optimize][aborted][sensor]") {
  const RunHistory expected = SensedHistory();
  InMemoryTrialStore store;
  Cell cell(store);
  // The first sensor loses its tags from its second sample on.
  const FakeSuccessSensorFactory sensors(FakeSensorInfo(1.0),
                                         {{.invalid_from_sample = 2}, {}});
  cell.sensors = &sensors;
  ScriptedOperator person;
  const OptimizeSummary outcome = cell.Run(SmallRequest(), &person);
  CHECK(outcome.ending == RunEnding::kFinished);
  CHECK(outcome.episodes_aborted == 1);
  const RunHistory history = store.LoadHistory("cell-run");
  RequireSameOutcomes(history, expected);
  REQUIRE(history.aborted.size() == 1);
  const EpisodeRecord& attempt = history.aborted[0];
  CHECK(attempt.set == EpisodeSet::kEvaluation);
  CHECK(attempt.index == 0);
  CHECK(attempt.seed == HeldOutEpisodeSeed(kRunSeed, 0));
  CHECK(attempt.steps == 4);  // 0.3 s after the last valid sample (step 1)
  CHECK(attempt.message ==
        "success sensor: moving_tag_not_seen in 3 of 3 frames for more than 0.25 s");
  // What the sensor saw last: the point after one step, before it stopped.
  CHECK(std::isfinite(attempt.measured_progress));
  CHECK(attempt.measured_progress >= 0.0);
  CHECK(attempt.measured_progress < attempt.final_progress);
  // The environment and the sensor were both made again for the rerun.
  CHECK(sensors.log.created == 2);
  CHECK(cell.script.configured == 2);
  CHECK(cell.script.halts == 1);
  REQUIRE(person.aborts.size() == 1);
  CHECK(person.aborts[0].message == attempt.message);
  CHECK(person.aborts[0].cell == "cell 0");
}

TEST_CASE("a sensor that cannot be made before its cell ever answered ends the run",
          "[application][optimize][aborted][sensor]") {
  InMemoryTrialStore store;
  Cell cell(store);
  const FakeSuccessSensorFactory sensors(FakeSensorInfo(1.0), {{}}, {0});
  cell.sensors = &sensors;
  ScriptedOperator person;
  CHECK_THROWS_AS(cell.Run(SmallRequest(), &person), SensorUnavailable);
  CHECK(person.aborts.empty());
  CHECK(store.LoadHistory("cell-run").episodes.empty());
}

TEST_CASE("a sensor unavailable after its cell answered is an attempt for the operator",
          "[application][optimize][aborted][sensor]") {
  const RunHistory expected = SensedHistory();
  // The first sensor's camera stops at its first Finish; the second cannot
  // be opened; the third works.
  const FakeSuccessSensorFactory sensors(FakeSensorInfo(1.0),
                                         {{.unavailable_at_finish = true}, {}}, {1});
  SECTION("with an operator: asked twice, nothing stored for those attempts") {
    InMemoryTrialStore store;
    Cell cell(store);
    cell.sensors = &sensors;
    ScriptedOperator person;
    const OptimizeSummary outcome = cell.Run(SmallRequest(), &person);
    CHECK(outcome.ending == RunEnding::kFinished);
    const RunHistory history = store.LoadHistory("cell-run");
    RequireSameOutcomes(history, expected);
    CHECK(history.aborted.empty());
    REQUIRE(person.aborts.size() == 2);
    CHECK(person.aborts[0].message == "fake camera: stopped delivering frames");
    CHECK(person.aborts[1].message == "fake camera of cell 0 cannot be opened");
    CHECK(person.aborts[0].episode == "evaluation 0, episode 0");
    CHECK(sensors.log.created == 3);
  }
  SECTION("without one: the run stops, resumable") {
    InMemoryTrialStore store;
    Cell cell(store);
    cell.sensors = &sensors;
    const OptimizeSummary stopped = cell.Run(SmallRequest(), nullptr);
    CHECK(stopped.ending == RunEnding::kInterrupted);
    CHECK(stopped.message.find("the success sensor is not available (fake camera: stopped "
                               "delivering frames) and no operator was given") !=
          std::string::npos);
    // A new process (here: a new OptimizeRun) with a working camera.
    const FakeSuccessSensorFactory working(FakeSensorInfo(1.0), {{}});
    cell.sensors = &working;
    CHECK(cell.Resume("cell-run", nullptr).ending == RunEnding::kFinished);
    RequireSameOutcomes(store.LoadHistory("cell-run"), expected);
  }
}

}  // namespace
}  // namespace boptgmm
