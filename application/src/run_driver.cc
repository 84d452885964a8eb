#include "run_driver.h"

#include <cmath>
#include <memory>
#include <sstream>
#include <utility>

#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/gmr.h"

namespace boptgmm {
namespace {

double Rate(int successes, int episodes) {
  return episodes > 0 ? static_cast<double>(successes) / episodes : std::nan("");
}

// Makes GMR controllers of `policy`, compiled once per batch, on the calling
// thread and only when an episode is to run: a replayed batch compiles
// nothing.
ControllerFactory CompileGmrControllers(const Gmm& policy) {
  auto compiled = std::make_shared<const GmrPolicy>(policy);
  return [compiled] { return std::make_unique<GmrController>(*compiled); };
}

}  // namespace

RunDriver::RunDriver(const OptimizePorts& ports, const RunRecord& record, RunHistory history,
                     const std::vector<Demonstration>& demos, bool resumed)
    : ports_(ports),
      name_(record.definition.name),
      settings_(SettingsFromConfiguration(record.definition.configuration)),
      base_(*record.definition.base_policy),
      demos_(demos),
      replay_(name_, ports.store.Describe(), std::move(history)),
      episodes_(ports.environments, ports.executor, ports.clock, ports.stop, ports.cell_operator,
                ports.sensors),
      earlier_seconds_(record.wall_seconds),
      start_(ports.clock.Monotonic()) {
  summary_.run = name_;
  summary_.settings = settings_;
  summary_.resumed = resumed;
}

OptimizeSummary RunDriver::Drive(const RunMethod& method) {
  try {
    ports_.store.SetRunStatus(name_, RunStatus::kRunning, earlier_seconds_, "");
    Report(RunEvent::kStarted, RunPhase::kBaseEvaluation,
           std::string(summary_.resumed ? "resuming" : "starting") + " run '" + name_ + "' (" +
               settings_.task + ", " + ToString(settings_.method) + ")");
    bool finished = EnsureEvaluation(0, -1, Eigen::VectorXd(), base_);
    if (finished) finished = method.Drive(*this);
    return Finish(finished);
  } catch (const std::exception& error) {
    // Best effort: the store may be what failed.
    try {
      ports_.store.SetRunStatus(name_, RunStatus::kInterrupted, WallSeconds(), error.what());
    } catch (...) {
    }
    throw;
  }
}

double RunDriver::WallSeconds() const {
  return earlier_seconds_ + (ports_.clock.Monotonic() - start_).count();
}

bool RunDriver::TargetReached() const {
  const std::optional<EvaluationRecord>& latest = summary_.latest();
  return settings_.target_success && latest &&
         Rate(latest->successes, latest->episodes) >= *settings_.target_success;
}

bool RunDriver::ShouldStop() const {
  return TargetReached() || ports_.stop.requested() || !episodes_.operator_stop().empty();
}

std::optional<std::vector<EpisodeRecord>> RunDriver::EnsureEpisodes(
    const EpisodeBatch& batch, const std::function<ControllerFactory()>& make_controllers) {
  std::vector<int> missing;
  for (int i = 0; i < static_cast<int>(batch.seeds.size()); ++i) {
    if (!replay_.Episode(batch.set, batch.owner, i, batch.seeds[static_cast<std::size_t>(i)])) {
      missing.push_back(i);
    }
  }
  if (missing.empty()) return Stored(batch);
  episodes_.Run(batch, missing, make_controllers(), [&](EpisodeRecord record) {
    if (record.reason == EpisodeStatus::kAborted) {
      // Kept for the record; the episode runs again and counts only then.
      ports_.store.AddAbortedEpisode(name_, record);
      ++summary_.episodes_aborted;
      Report(RunEvent::kEpisodeAborted, phase_,
             std::string(batch.set == EpisodeSet::kTraining ? "trial " : "evaluation ") +
                 std::to_string(batch.owner) + " episode " + std::to_string(record.index) +
                 " aborted after " + std::to_string(record.steps) + " steps (" + record.message +
                 "); it runs again with the same seed");
      return;
    }
    ports_.store.AddEpisode(name_, record);
    ++summary_.episodes_run;
    replay_.Remember(std::move(record));
    Report(RunEvent::kEpisode, phase_, "");
  });
  return Stored(batch);
}

std::optional<std::vector<EpisodeRecord>> RunDriver::Stored(const EpisodeBatch& batch) const {
  std::vector<EpisodeRecord> records;
  records.reserve(batch.seeds.size());
  for (int i = 0; i < static_cast<int>(batch.seeds.size()); ++i) {
    const EpisodeRecord* record =
        replay_.Episode(batch.set, batch.owner, i, batch.seeds[static_cast<std::size_t>(i)]);
    if (record == nullptr) return std::nullopt;
    records.push_back(*record);
  }
  return records;
}

bool RunDriver::EnsureEvaluation(int number, int trial, const Eigen::VectorXd& update,
                                 const Gmm& policy) {
  phase_ = number == 0 ? RunPhase::kBaseEvaluation : RunPhase::kIncumbentEvaluation;
  replay_.CheckEvaluation(number, trial, update);
  const EvaluationRecord* stored = replay_.Evaluation(number);
  EvaluationRecord evaluation;
  if (stored != nullptr) {
    evaluation = *stored;
  } else {
    evaluation.number = number;
    evaluation.trial = trial;
    evaluation.update = update;
    evaluation.training_episodes = replay_.TrainingEpisodesBefore(trial + 1);
    evaluation.episodes = settings_.deep_eval_episodes;
    ports_.store.AddEvaluation(name_, evaluation);
  }
  evaluation_size_ = evaluation.episodes;
  EpisodeBatch batch{.set = EpisodeSet::kEvaluation, .owner = number, .seeds = {}};
  batch.seeds.resize(static_cast<std::size_t>(evaluation.episodes));
  for (int i = 0; i < evaluation.episodes; ++i) {
    batch.seeds[static_cast<std::size_t>(i)] = HeldOutEpisodeSeed(settings_.seed, i);
  }
  const auto records = EnsureEpisodes(batch, [&] { return CompileGmrControllers(policy); });
  if (!records) return false;
  int successes = 0;
  for (const EpisodeRecord& record : *records) successes += record.success() ? 1 : 0;
  if (evaluation.status != EvaluationStatus::kComplete) {
    ports_.store.CompleteEvaluation(name_, number, successes);
    evaluation.status = EvaluationStatus::kComplete;
  }
  evaluation.successes = successes;
  (number == 0 ? summary_.base : summary_.incumbent) = evaluation;
  evaluation_size_ = 0;
  if (stored != nullptr && stored->status == EvaluationStatus::kComplete) {
    ++replayed_evaluations_;  // reported before; stay quiet on resume
    return true;
  }
  AnnounceReplay();
  std::ostringstream message;
  message << (number == 0 ? "base policy" : "incumbent of trial " + std::to_string(trial))
          << ": " << successes << "/" << evaluation.episodes << " held-out successes";
  Report(RunEvent::kEvaluation, phase_, message.str());
  return true;
}

bool RunDriver::Evaluate(int trial, const Eigen::VectorXd& update, const Gmm& policy) {
  return EnsureEvaluation(next_evaluation_++, trial, update, policy);
}

void RunDriver::StoreTrial(int number, const Eigen::VectorXd& update, const std::string& note,
                           const TrialVerdict* invalid) {
  // A rejected update's reason is not checked on resume: only whether it
  // was rejected.
  replay_.CheckTrial(number, update, invalid != nullptr, invalid ? nullptr : &note);
  if (replay_.Trial(number) != nullptr) return;
  TrialRecord trial;
  trial.number = number;
  trial.update = update;
  trial.status = invalid ? TrialStatus::kInvalid : TrialStatus::kPending;
  trial.episodes = invalid ? 0 : settings_.episodes_per_trial;
  trial.cost = invalid ? invalid->cost : std::nan("");
  trial.message = note;
  ports_.store.AddTrial(name_, trial);
  replay_.RememberTrial();
}

std::optional<TrialResult> RunDriver::RunTrial(int number, const Eigen::VectorXd& update,
                                               const std::string& note, const Gmm& policy,
                                               EpisodeRecording recording) {
  return Trial(number, update, note, [&] { return CompileGmrControllers(policy); }, recording);
}

std::optional<TrialResult> RunDriver::RunTrial(int number, const Eigen::VectorXd& update,
                                               const std::string& note,
                                               const ControllerFactory& controllers,
                                               EpisodeRecording recording) {
  return Trial(number, update, note, [&] { return controllers; }, recording);
}

std::optional<TrialResult> RunDriver::Trial(int number, const Eigen::VectorXd& update,
                                            const std::string& note,
                                            const std::function<ControllerFactory()>& controllers,
                                            EpisodeRecording recording) {
  if (number != trials_) {
    throw InvalidArgument("run '" + name_ + "': the method ran trial " + std::to_string(number) +
                          " where trial " + std::to_string(trials_) + " is next");
  }
  StoreTrial(number, update, note, nullptr);
  phase_ = RunPhase::kTraining;
  EpisodeBatch batch{.set = EpisodeSet::kTraining, .owner = number, .seeds = {},
                     .recording = recording};
  batch.seeds.resize(static_cast<std::size_t>(settings_.episodes_per_trial));
  for (int i = 0; i < settings_.episodes_per_trial; ++i) {
    batch.seeds[static_cast<std::size_t>(i)] = TrainingEpisodeSeed(settings_.seed, number, i);
  }
  std::optional<std::vector<EpisodeRecord>> records = EnsureEpisodes(batch, controllers);
  if (!records) return std::nullopt;
  TrialResult result{.verdict = JudgeTrial(*records), .episodes = std::move(*records)};
  const TrialRecord* stored = replay_.Trial(number);
  if (stored == nullptr || stored->status == TrialStatus::kPending) {
    ports_.store.CompleteTrial(name_, number, result.verdict.successes, result.verdict.cost);
  }
  ++trials_;
  last_trial_success_ = result.verdict.success_rate();
  ReportTrial(number, result.verdict, "");
  return result;
}

void RunDriver::RejectTrial(int number, const Eigen::VectorXd& update, const std::string& why) {
  if (number != trials_) {
    throw InvalidArgument("run '" + name_ + "': the method rejected trial " +
                          std::to_string(number) + " where trial " + std::to_string(trials_) +
                          " is next");
  }
  const TrialVerdict verdict = InvalidTrial();
  StoreTrial(number, update, why, &verdict);
  ++trials_;
  ReportTrial(number, verdict, why);
}

void RunDriver::AnnounceReplay() {
  // After a resume, one line says how much of the stored history was
  // replayed, instead of repeating every stored trial's line.
  if (replay_announced_) return;
  replay_announced_ = true;
  if (replayed_trials_ == 0 && replayed_evaluations_ == 0) return;
  Report(RunEvent::kStarted, phase_,
         "replayed " + std::to_string(replayed_trials_) + " stored trials and " +
             std::to_string(replayed_evaluations_) + " deep evaluations");
}

void RunDriver::ReportTrial(int number, const TrialVerdict& verdict, const std::string& why) {
  const TrialRecord* stored = replay_.Trial(number);
  if (stored != nullptr && stored->status != TrialStatus::kPending) {
    ++replayed_trials_;  // stored, and its status write is stored too
    return;
  }
  AnnounceReplay();
  std::ostringstream message;
  message << "trial " << number << ": ";
  if (verdict.fate == TrialFate::kInvalid) {
    message << "invalid update (" << why << ")";
  } else {
    message << verdict.successes << "/" << verdict.counted << " successes";
  }
  ports_.store.SetRunStatus(name_, RunStatus::kRunning, WallSeconds(), "");
  Report(RunEvent::kTrial, RunPhase::kTraining, message.str());
}

OptimizeSummary RunDriver::Finish(bool finished) {
  // A finished run has replayed everything stored: a stored step past the
  // end means this build would have stopped earlier than the one that wrote
  // it (or the history was altered), and finishing would ignore it.
  if (finished && replay_.Trial(trials_) != nullptr) {
    Mismatch("stored trial " + std::to_string(trials_) + " lies past the end this build reaches (" +
             std::to_string(trials_) + " trials)");
  }
  if (finished && replay_.Evaluation(next_evaluation_) != nullptr) {
    Mismatch("stored evaluation " + std::to_string(next_evaluation_) +
             " lies past the end this build reaches (" + std::to_string(next_evaluation_) +
             " deep evaluations)");
  }
  summary_.ending = finished ? RunEnding::kFinished : RunEnding::kInterrupted;
  summary_.trials = replay_.stored_trials();
  summary_.training_episodes = replay_.training_episodes();
  summary_.wall_seconds = WallSeconds();
  summary_.call_seconds = (ports_.clock.Monotonic() - start_).count();
  summary_.optimizer_seconds = method_seconds_.count();
  if (finished) {
    summary_.message = TargetReached() ? "target reached" : "training-episode budget spent";
  } else {
    summary_.message = episodes_.operator_stop().empty() ? "interrupted by a stop request"
                                                         : episodes_.operator_stop();
  }
  ports_.store.SetRunStatus(name_, finished ? RunStatus::kFinished : RunStatus::kInterrupted,
                            summary_.wall_seconds, finished ? "" : summary_.message);
  Report(RunEvent::kStopped, RunPhase::kStopped, summary_.message);
  return summary_;
}

void RunDriver::Report(RunEvent event, RunPhase phase, const std::string& message) {
  RunProgress progress;
  progress.event = event;
  progress.phase = phase;
  progress.run = name_;
  progress.training_episodes = replay_.training_episodes();
  progress.training_budget = settings_.max_trials() * settings_.episodes_per_trial;
  progress.evaluation_episodes = replay_.evaluation_episodes();
  progress.evaluation_size = evaluation_size_;
  progress.trials = trials_;
  progress.trial_success = last_trial_success_;
  progress.base_success =
      summary_.base ? Rate(summary_.base->successes, summary_.base->episodes) : std::nan("");
  progress.incumbent_success =
      summary_.incumbent ? Rate(summary_.incumbent->successes, summary_.incumbent->episodes)
                         : progress.base_success;
  progress.elapsed = ports_.clock.Monotonic() - start_;
  progress.earlier = std::chrono::duration<double>(earlier_seconds_);
  progress.message = message;
  ports_.progress.Report(progress);
}

}  // namespace boptgmm
