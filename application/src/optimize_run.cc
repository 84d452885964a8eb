#include "boptgmm/application/optimize_run.h"

#include <chrono>
#include <cmath>
#include <memory>
#include <sstream>
#include <utility>

#include "boptgmm/application/episodes.h"
#include "boptgmm/application/run_method.h"
#include "boptgmm/domain/bits.h"
#include "run_driver.h"

namespace boptgmm {
namespace {

constexpr const char* kFingerprintKey = "online.demonstrations";

// Shortest text with `significant` digits ("62", "0.958").
std::string Significant(double value, int significant) {
  std::ostringstream out;
  out.precision(significant);
  out << value;
  return out.str();
}

std::string Percent(const std::optional<EvaluationRecord>& evaluation) {
  if (!evaluation || evaluation->episodes == 0) return "--";
  const ProportionInterval interval = WilsonInterval(evaluation->successes, evaluation->episodes);
  return Significant(100.0 * evaluation->successes / evaluation->episodes, 3) + " % (" +
         std::to_string(evaluation->successes) + "/" + std::to_string(evaluation->episodes) +
         ", 95 % CI " + Significant(100.0 * interval.low, 3) + "-" +
         Significant(100.0 * interval.high, 3) + " %)";
}

void CheckFingerprint(const RunDefinition& run, const std::vector<Demonstration>& demonstrations) {
  const auto fingerprint = ConfigurationValue(run.configuration, kFingerprintKey);
  if (fingerprint && *fingerprint != DemonstrationFingerprint(demonstrations)) {
    throw RunMismatchError("run '" + run.name + "' refits on demonstrations with fingerprint " +
                           *fingerprint + ", the given ones have " +
                           DemonstrationFingerprint(demonstrations));
  }
}

}  // namespace

const char* ToString(RunEnding ending) {
  switch (ending) {
    case RunEnding::kFinished:
      return "finished";
    case RunEnding::kAlreadyFinished:
      return "already finished";
    case RunEnding::kInterrupted:
      return "interrupted";
  }
  return "unknown";
}

std::string OptimizeSummary::Report() const {
  std::ostringstream out;
  out << "run " << run << ": " << ToString(ending) << " (" << message << ")\n"
      << "  trials " << trials << ", training episodes " << training_episodes
      << ", episodes run now " << episodes_run
      << (episodes_aborted > 0
              ? "; " + std::to_string(episodes_aborted) +
                    (episodes_aborted == 1 ? " aborted attempt" : " aborted attempts") +
                    " stored apart (each episode runs again, now or on resume)"
              : std::string())
      << "\n"
      << "  base policy  " << Percent(base) << "\n"
      << "  incumbent    " << Percent(latest()) << "\n"
      << "  held-out episodes: bopt-gmm evaluate --seed " << HeldOutSeed(settings.seed)
      << " --episodes " << settings.deep_eval_episodes << "\n"
      << "  wall time " << Significant(wall_seconds, 4) << " s (this call "
      << Significant(call_seconds, 4) << " s, optimiser " << Significant(optimizer_seconds, 3)
      << " s)\n";
  return out.str();
}

std::string DemonstrationFingerprint(const std::vector<Demonstration>& demonstrations) {
  Fnv1a hash;
  for (const Demonstration& demo : demonstrations) {
    hash.Add(demo.times).Add(demo.positions);
    if (demo.velocities) hash.Add(*demo.velocities);
  }
  return hash.Hex();
}

OptimizeSummary OptimizeRun::Run(const OptimizeRequest& request) {
  std::string error;
  if (!IsValidRunName(request.run)) {
    throw InvalidArgument("run name '" + request.run +
                          "' is invalid (1-64 characters of A-Z a-z 0-9 _ . -)");
  }
  if (!request.settings.IsValid(&error)) throw InvalidArgument("optimise settings: " + error);
  if (!request.base_policy) throw InvalidArgument("optimise: no base policy given");
  const Gmm& base_policy = *request.base_policy;
  if (base_policy.state_dim() != 3) {
    throw InvalidArgument("the base policy's state dimension is " +
                          std::to_string(base_policy.state_dim()) + ", the tasks need 3");
  }
  RunConfiguration extra = request.extra;
  const RunMethod& method = MethodOf(request.settings.method);
  if (method.NeedsDemonstrations()) {
    if (request.demonstrations.empty()) {
      throw InvalidArgument(std::string("the ") + ToString(request.settings.method) +
                            " method needs the demonstrations the base policy was fitted to");
    }
    extra.emplace_back(kFingerprintKey, DemonstrationFingerprint(request.demonstrations));
  }
  const RunConfiguration configuration = ToConfiguration(request.settings, extra);
  // Validate before anything is stored.
  method.Validate(request.settings, base_policy);

  std::optional<RunRecord> record = ports_.store.FindRun(request.run);
  const bool resumed = record.has_value();
  if (!record && ports_.stop.requested()) {
    // Stopped while the caller prepared the run (e.g. recording demos):
    // store nothing rather than a run that never started.
    OptimizeSummary summary;
    summary.ending = RunEnding::kInterrupted;
    summary.run = request.run;
    summary.settings = request.settings;
    summary.message = "stopped before the run started; nothing was stored";
    return summary;
  }
  if (!record) {
    RunDefinition definition;
    definition.name = request.run;
    definition.seed = request.settings.seed;
    definition.kind = ToString(request.settings.method);
    definition.configuration = configuration;
    definition.base_policy = base_policy;
    definition.software_version = request.software_version;
    definition.created_utc = ports_.clock.UtcTimestamp();
    ports_.store.CreateRun(definition);
    record = ports_.store.FindRun(request.run);
    if (!record) {
      throw TrialStoreError(TrialStoreError::Kind::kIo,
                            ports_.store.Describe() + ": run '" + request.run +
                                "' was created but cannot be read back");
    }
  } else {
    std::string difference = DescribeDifference(record->definition.configuration, configuration);
    if (!record->definition.base_policy ||
        !BitEqual(*record->definition.base_policy, base_policy)) {
      difference += "  base policy: the stored one differs from the requested one\n";
    }
    if (!difference.empty()) {
      throw RunMismatchError("run '" + request.run + "' exists in " + ports_.store.Describe() +
                             " with another configuration:\n" + difference +
                             "Resume it with `bopt-gmm resume`, or choose another --run name.");
    }
  }
  return Continue(*record, request.demonstrations, resumed);
}

OptimizeSummary OptimizeRun::Resume(const std::string& run,
                                    const std::vector<Demonstration>& demonstrations) {
  const std::optional<RunRecord> record = ports_.store.FindRun(run);
  if (!record) {
    std::string known;
    for (const RunRecord& other : ports_.store.ListRuns()) {
      known += (known.empty() ? "" : ", ") + other.definition.name;
    }
    throw TrialStoreError(TrialStoreError::Kind::kNotFound,
                          ports_.store.Describe() + ": no run named '" + run + "' (runs: " +
                              (known.empty() ? "none" : known) + ")");
  }
  CheckFingerprint(record->definition, demonstrations);
  return Continue(*record, demonstrations, true);
}

OptimizeSummary OptimizeRun::Continue(const RunRecord& record,
                                      const std::vector<Demonstration>& demos, bool resumed) {
  if (record.status == RunStatus::kFinished) {
    OptimizeSummary summary;
    summary.ending = RunEnding::kAlreadyFinished;
    summary.run = record.definition.name;
    summary.settings = SettingsFromConfiguration(record.definition.configuration);
    summary.resumed = true;
    summary.wall_seconds = record.wall_seconds;
    const RunHistory history = ports_.store.LoadHistory(record.definition.name);
    summary.trials = static_cast<int>(history.trials.size());
    for (const EpisodeRecord& episode : history.episodes) {
      if (episode.set == EpisodeSet::kTraining) ++summary.training_episodes;
    }
    for (const EvaluationRecord& evaluation : history.evaluations) {
      if (evaluation.status != EvaluationStatus::kComplete) continue;
      (evaluation.number == 0 ? summary.base : summary.incumbent) = evaluation;
    }
    summary.message = "the run had already finished";
    return summary;
  }
  const std::unique_ptr<RunLock> lock = ports_.store.LockRun(record.definition.name);
  // Reload under the lock: another process may have written until now.
  const std::optional<RunRecord> current = ports_.store.FindRun(record.definition.name);
  if (!current) {
    throw TrialStoreError(TrialStoreError::Kind::kNotFound,
                          ports_.store.Describe() + ": run '" + record.definition.name +
                              "' disappeared");
  }
  if (current->status == RunStatus::kFinished) return Continue(*current, demos, resumed);
  if (!current->definition.base_policy) {
    throw TrialStoreError(TrialStoreError::Kind::kCorrupt,
                          ports_.store.Describe() + ": run '" + record.definition.name +
                              "' has no base policy");
  }
  RunDriver driver(ports_, *current, ports_.store.LoadHistory(current->definition.name), demos,
                   resumed);
  return driver.Drive(MethodOf(driver.settings().method));
}

int IncumbentEvaluation(const RunHistory& history) {
  int incumbent = 0;
  for (const EvaluationRecord& evaluation : history.evaluations) {
    if (evaluation.status == EvaluationStatus::kComplete) incumbent = evaluation.number;
  }
  return incumbent;
}

Gmm PolicyOfEvaluation(const RunHistory& history, int number,
                       const std::vector<Demonstration>& demonstrations,
                       std::chrono::duration<double> control_period) {
  const RunDefinition& run = history.run.definition;
  if (!run.base_policy) {
    throw InvalidArgument("run '" + run.name + "' has no base policy");
  }
  const EvaluationRecord* evaluation = nullptr;
  for (const EvaluationRecord& candidate : history.evaluations) {
    if (candidate.number == number) evaluation = &candidate;
  }
  if (evaluation == nullptr) {
    throw InvalidArgument("run '" + run.name + "' has no deep evaluation " +
                          std::to_string(number) + " (it has " +
                          std::to_string(history.evaluations.size()) + ")");
  }
  if (evaluation->trial < 0) return *run.base_policy;
  CheckFingerprint(run, demonstrations);
  const OptimizeSettings settings = SettingsFromConfiguration(run.configuration);
  return MethodOf(settings.method).PolicyOf(history, *evaluation, demonstrations, control_period);
}

}  // namespace boptgmm
