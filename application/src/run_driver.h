#pragma once
// The run driver: one call's pass over a run's step sequence. It implements
// RunSteps for the method, replaying stored steps (RunReplay) and performing
// missing ones (EpisodeBatchRunner, the store), and keeps the progress and
// the summary.

#include <chrono>
#include <cmath>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "boptgmm/application/optimize_run.h"
#include "boptgmm/application/run_method.h"
#include "episode_batch.h"
#include "run_replay.h"

namespace boptgmm {

class RunDriver final : public RunSteps {
 public:
  // `record` is the stored run (read under its lock), `history` its stored
  // steps; `demos` must outlive the driver.
  RunDriver(const OptimizePorts& ports, const RunRecord& record, RunHistory history,
            const std::vector<Demonstration>& demos, bool resumed);

  // Deep-evaluates the base, then lets `method` drive the trials; marks the
  // run finished or interrupted. On an exception the run is marked
  // interrupted with its message (when the store still works) and the
  // exception passes.
  OptimizeSummary Drive(const RunMethod& method);

  // RunSteps.
  const std::string& run() const override { return name_; }
  const OptimizeSettings& settings() const override { return settings_; }
  const Gmm& base_policy() const override { return base_; }
  const std::vector<Demonstration>& demonstrations() const override { return demos_; }
  const EnvironmentInfo& environment() const override { return ports_.environments.info(); }
  bool ShouldStop() const override;
  bool TargetReached() const override;
  std::optional<TrialResult> RunTrial(int number, const Eigen::VectorXd& update,
                                      const std::string& note, const Gmm& policy,
                                      EpisodeRecording recording) override;
  std::optional<TrialResult> RunTrial(int number, const Eigen::VectorXd& update,
                                      const std::string& note,
                                      const ControllerFactory& controllers,
                                      EpisodeRecording recording) override;
  void RejectTrial(int number, const Eigen::VectorXd& update, const std::string& why) override;
  bool Evaluate(int trial, const Eigen::VectorXd& update, const Gmm& policy) override;
  void AddMethodTime(std::chrono::duration<double> time) override { method_seconds_ += time; }
  std::chrono::duration<double> Now() const override { return ports_.clock.Monotonic(); }
  [[noreturn]] void Mismatch(const std::string& what) const override { replay_.Mismatch(what); }

 private:
  double WallSeconds() const;
  // Stores trial `number` unless it is stored (then checks it).
  void StoreTrial(int number, const Eigen::VectorXd& update, const std::string& note,
                  const TrialVerdict* invalid);
  // The batch's records, running the ones not stored; nullopt when a stop
  // left some unrun.
  // `make_controllers` is called (once) only when an episode is missing.
  std::optional<std::vector<EpisodeRecord>> EnsureEpisodes(
      const EpisodeBatch& batch, const std::function<ControllerFactory()>& make_controllers);
  // The batch's stored records, or nullopt when some are not stored.
  std::optional<std::vector<EpisodeRecord>> Stored(const EpisodeBatch& batch) const;
  // RunTrial's body; refuses a trial that is not the next one.
  std::optional<TrialResult> Trial(int number, const Eigen::VectorXd& update,
                                   const std::string& note,
                                   const std::function<ControllerFactory()>& controllers,
                                   EpisodeRecording recording);
  // Deep evaluation `number` of `policy` (stored or new). False when
  // interrupted.
  bool EnsureEvaluation(int number, int trial, const Eigen::VectorXd& update, const Gmm& policy);
  OptimizeSummary Finish(bool finished);
  void AnnounceReplay();
  void ReportTrial(int number, const TrialVerdict& verdict, const std::string& why);
  void Report(RunEvent event, RunPhase phase, const std::string& message);

  const OptimizePorts& ports_;
  std::string name_;
  OptimizeSettings settings_;
  Gmm base_;
  const std::vector<Demonstration>& demos_;
  RunReplay replay_;
  EpisodeBatchRunner episodes_;
  double earlier_seconds_ = 0.0;
  std::chrono::duration<double> start_;
  std::chrono::duration<double> method_seconds_{0.0};
  OptimizeSummary summary_;
  RunPhase phase_ = RunPhase::kBaseEvaluation;
  int next_evaluation_ = 1;
  int evaluation_size_ = 0;
  // Trials passed in this call (replayed or run), for progress.
  int trials_ = 0;
  int replayed_trials_ = 0;
  int replayed_evaluations_ = 0;
  bool replay_announced_ = false;
  double last_trial_success_ = std::nan("");
};

}  // namespace boptgmm
