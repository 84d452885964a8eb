#include <cmath>
#include <cstdio>
#include <iterator>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "boptgmm/application/ports/environment.h"
#include "boptgmm/application/ports/run_events.h"
#include "boptgmm/application/ports/trial_store.h"
#include "boptgmm/domain/errors.h"

namespace boptgmm {
namespace {

template <typename Enum, std::size_t N>
Enum ParseName(std::string_view text, const std::string_view (&names)[N], const char* what) {
  for (std::size_t i = 0; i < N; ++i) {
    if (names[i] == text) return static_cast<Enum>(i);
  }
  std::string known;
  for (std::size_t i = 0; i < N; ++i) known += (i ? ", " : "") + std::string(names[i]);
  throw InvalidArgument("unknown " + std::string(what) + " '" + std::string(text) +
                        "' (known: " + known + ")");
}

constexpr std::string_view kRunStatusNames[] = {"running", "interrupted", "finished"};
constexpr std::string_view kTrialStatusNames[] = {"pending", "complete", "invalid"};
constexpr std::string_view kEpisodeSetNames[] = {"training", "evaluation"};
constexpr std::string_view kEvaluationStatusNames[] = {"pending", "complete"};

}  // namespace

std::string_view ToString(RunStatus status) {
  return kRunStatusNames[static_cast<int>(status)];
}
RunStatus RunStatusFromString(std::string_view text) {
  return ParseName<RunStatus>(text, kRunStatusNames, "run status");
}
std::string_view ToString(TrialStatus status) {
  return kTrialStatusNames[static_cast<int>(status)];
}
TrialStatus TrialStatusFromString(std::string_view text) {
  return ParseName<TrialStatus>(text, kTrialStatusNames, "trial status");
}
std::string_view ToString(EpisodeSet set) { return kEpisodeSetNames[static_cast<int>(set)]; }
std::string_view ToString(EvaluationStatus status) {
  return kEvaluationStatusNames[static_cast<int>(status)];
}
EvaluationStatus EvaluationStatusFromString(std::string_view text) {
  return ParseName<EvaluationStatus>(text, kEvaluationStatusNames, "evaluation status");
}

EpisodeStatus EpisodeReasonFromString(std::string_view text) {
  constexpr EpisodeStatus kReasons[] = {EpisodeStatus::kSuccess, EpisodeStatus::kHorizon,
                                        EpisodeStatus::kLeftWorkspace,
                                        EpisodeStatus::kSimulationError};
  std::string known;
  for (const EpisodeStatus reason : kReasons) {
    if (ToString(reason) == text) return reason;
    known += (known.empty() ? "" : ", ") + std::string(ToString(reason));
  }
  throw InvalidArgument("unknown episode end reason '" + std::string(text) + "' (known: " + known +
                        ")");
}

const char* ToString(RunPhase phase) {
  switch (phase) {
    case RunPhase::kBaseEvaluation:
      return "base evaluation";
    case RunPhase::kTraining:
      return "training";
    case RunPhase::kIncumbentEvaluation:
      return "incumbent evaluation";
    case RunPhase::kStopped:
      return "stopped";
  }
  return "unknown";
}

// The contract checks of the trial-store ports (Drake's DRAKE_THROW_UNLESS
// style): each names the method, the record and the offending value.
namespace {

[[noreturn]] void Refuse(const char* method, const std::string& subject,
                         const std::string& problem) {
  throw InvalidArgument(std::string("TrialStore::") + method + ": " + subject + ": " + problem);
}

std::string RunSubject(const std::string& run) { return "run '" + run + "'"; }

std::string RecordSubject(const std::string& run, const char* kind, int number) {
  return RunSubject(run) + " " + kind + " " + std::to_string(number);
}

std::string EpisodeSubject(const std::string& run, const EpisodeRecord& episode) {
  return RecordSubject(run, episode.set == EpisodeSet::kEvaluation ? "evaluation" : "trial",
                       episode.owner) +
         " episode " + std::to_string(episode.index);
}

// %.17g, so that the message shows the value that was refused exactly.
std::string Number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", value);
  return text;
}

void RequireRunName(const char* method, const std::string& name) {
  if (!IsValidRunName(name)) {
    Refuse(method, RunSubject(name), "invalid run name (1-64 characters of A-Z a-z 0-9 _ . -)");
  }
}

void RequireNonNegative(const char* method, const std::string& subject, const char* field,
                        int value) {
  if (value < 0) Refuse(method, subject, std::string(field) + " = " + std::to_string(value) + " is negative");
}

void RequireFiniteEntries(const char* method, const std::string& subject, const char* field,
                          const Eigen::Ref<const Eigen::MatrixXd>& values) {
  for (Eigen::Index c = 0; c < values.cols(); ++c) {
    for (Eigen::Index r = 0; r < values.rows(); ++r) {
      if (!std::isfinite(values(r, c))) {
        Refuse(method, subject,
               std::string(field) + "(" + std::to_string(r) +
                   (values.cols() > 1 ? ", " + std::to_string(c) : std::string()) + ") = " +
                   Number(values(r, c)) + " is not finite");
      }
    }
  }
}

void RequireCompletable(const char* method, const std::string& subject, bool pending,
                        std::string_view stored_status, int successes, int stored_episodes) {
  if (!pending) Refuse(method, subject, "is " + std::string(stored_status) + ", not pending");
  if (successes > stored_episodes) {
    Refuse(method, subject,
           "successes = " + std::to_string(successes) + " exceeds its " +
               std::to_string(stored_episodes) + " episodes");
  }
}

}  // namespace

std::optional<RunRecord> TrialStoreReader::FindRun(const std::string& name) {
  RequireRunName("FindRun", name);
  return DoFindRun(name);
}

bool TrialStoreReader::IsRunLocked(const std::string& name) {
  RequireRunName("IsRunLocked", name);
  return DoIsRunLocked(name);
}

RunHistory TrialStoreReader::LoadHistory(const std::string& run) {
  RequireRunName("LoadHistory", run);
  return DoLoadHistory(run);
}

void TrialStore::CreateRun(const RunDefinition& run) {
  constexpr const char* kMethod = "CreateRun";
  RequireRunName(kMethod, run.name);
  const std::string subject = RunSubject(run.name);
  if (run.kind.empty()) Refuse(kMethod, subject, "the kind is empty");
  if (run.configuration.empty()) Refuse(kMethod, subject, "the configuration is empty");
  for (std::size_t i = 0; i < run.configuration.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (run.configuration[j].first == run.configuration[i].first) {
        Refuse(kMethod, subject,
               "the configuration repeats key '" + run.configuration[i].first + "' (entries " +
                   std::to_string(j) + " and " + std::to_string(i) + ")");
      }
    }
  }
  if (!run.base_policy) Refuse(kMethod, subject, "there is no base policy");
  DoCreateRun(run);
}

std::unique_ptr<RunLock> TrialStore::LockRun(const std::string& name) {
  RequireRunName("LockRun", name);
  return DoLockRun(name);
}

void TrialStore::SetRunStatus(const std::string& name, RunStatus status, double wall_seconds,
                              const std::string& message) {
  constexpr const char* kMethod = "SetRunStatus";
  RequireRunName(kMethod, name);
  const int status_value = static_cast<int>(status);
  if (status_value < 0 || status_value >= static_cast<int>(std::size(kRunStatusNames))) {
    Refuse(kMethod, RunSubject(name), "status " + std::to_string(status_value) + " is not a RunStatus");
  }
  if (!std::isfinite(wall_seconds) || wall_seconds < 0.0) {
    Refuse(kMethod, RunSubject(name),
           "wall_seconds = " + Number(wall_seconds) + " must be finite and >= 0");
  }
  DoSetRunStatus(name, status, wall_seconds, message);
}

void TrialStore::AddTrial(const std::string& run, const TrialRecord& trial) {
  constexpr const char* kMethod = "AddTrial";
  RequireRunName(kMethod, run);
  const std::string subject = RecordSubject(run, "trial", trial.number);
  RequireNonNegative(kMethod, subject, "number", trial.number);
  RequireNonNegative(kMethod, subject, "episodes", trial.episodes);
  if (trial.successes != 0) {
    Refuse(kMethod, subject,
           "successes = " + std::to_string(trial.successes) + " (must be 0 until CompleteTrial)");
  }
  switch (trial.status) {
    case TrialStatus::kPending:
      if (!std::isnan(trial.cost)) {
        Refuse(kMethod, subject, "a pending trial's cost is NaN, not " + Number(trial.cost));
      }
      break;
    case TrialStatus::kInvalid:
      if (std::isinf(trial.cost)) {
        Refuse(kMethod, subject,
               "an invalid trial's cost = " + Number(trial.cost) + " (need NaN or a finite cost)");
      }
      break;
    default:
      Refuse(kMethod, subject,
             "status " + std::to_string(static_cast<int>(trial.status)) +
                 " is neither pending nor invalid (complete a trial with CompleteTrial)");
  }
  RequireFiniteEntries(kMethod, subject, "update", trial.update);
  DoAddTrial(run, trial);
}

void TrialStore::CompleteTrial(const std::string& run, int number, int successes, double cost) {
  constexpr const char* kMethod = "CompleteTrial";
  RequireRunName(kMethod, run);
  const std::string subject = RecordSubject(run, "trial", number);
  RequireNonNegative(kMethod, subject, "number", number);
  RequireNonNegative(kMethod, subject, "successes", successes);
  // NaN is the cost of a trial told as failed (none of its episodes counted).
  if (std::isinf(cost)) {
    Refuse(kMethod, subject, "cost = " + Number(cost) + " (need a finite or NaN cost)");
  }
  if (std::isnan(cost) && successes != 0) {
    Refuse(kMethod, subject,
           "cost = nan with successes = " + std::to_string(successes) +
               " (a trial told as failed has no counted episode, so no success)");
  }
  DoCompleteTrial(run, number, successes, cost);
}

void TrialStore::AddEvaluation(const std::string& run, const EvaluationRecord& evaluation) {
  constexpr const char* kMethod = "AddEvaluation";
  RequireRunName(kMethod, run);
  const std::string subject = RecordSubject(run, "evaluation", evaluation.number);
  RequireNonNegative(kMethod, subject, "number", evaluation.number);
  RequireNonNegative(kMethod, subject, "episodes", evaluation.episodes);
  RequireNonNegative(kMethod, subject, "training_episodes", evaluation.training_episodes);
  if (evaluation.trial < -1) {
    Refuse(kMethod, subject,
           "trial = " + std::to_string(evaluation.trial) + " (-1 for the base policy, else >= 0)");
  }
  if (evaluation.status != EvaluationStatus::kPending) {
    Refuse(kMethod, subject,
           "status " + std::to_string(static_cast<int>(evaluation.status)) +
               " is not pending (complete an evaluation with CompleteEvaluation)");
  }
  if (evaluation.successes != 0) {
    Refuse(kMethod, subject,
           "successes = " + std::to_string(evaluation.successes) +
               " (must be 0 until CompleteEvaluation)");
  }
  RequireFiniteEntries(kMethod, subject, "update", evaluation.update);
  DoAddEvaluation(run, evaluation);
}

void TrialStore::CompleteEvaluation(const std::string& run, int number, int successes) {
  constexpr const char* kMethod = "CompleteEvaluation";
  RequireRunName(kMethod, run);
  const std::string subject = RecordSubject(run, "evaluation", number);
  RequireNonNegative(kMethod, subject, "number", number);
  RequireNonNegative(kMethod, subject, "successes", successes);
  DoCompleteEvaluation(run, number, successes);
}

namespace {

// AddEpisode's and AddAbortedEpisode's checks of what names the episode;
// returns the episode's subject for messages.
std::string CheckEpisodeKey(const char* method, const std::string& run,
                            const EpisodeRecord& episode) {
  RequireRunName(method, run);
  std::string subject = EpisodeSubject(run, episode);
  if (episode.set != EpisodeSet::kTraining && episode.set != EpisodeSet::kEvaluation) {
    Refuse(method, subject, "set " + std::to_string(static_cast<int>(episode.set)) + " is not an EpisodeSet");
  }
  RequireNonNegative(method, subject, "owner", episode.owner);
  RequireNonNegative(method, subject, "index", episode.index);
  RequireNonNegative(method, subject, "steps", episode.steps);
  return subject;
}

// NaN means "not measured"; an infinite progress is no measurement.
void RequireMeasuredProgress(const char* method, const std::string& subject, double progress) {
  if (std::isinf(progress)) {
    Refuse(method, subject,
           "measured_progress = " + Number(progress) + " is infinite (NaN means not measured)");
  }
}

void RequireDuration(const char* method, const std::string& subject, double seconds) {
  if (!std::isfinite(seconds) || seconds < 0.0) {
    Refuse(method, subject, "duration_seconds = " + Number(seconds) + " must be finite and >= 0");
  }
}

}  // namespace

void TrialStore::AddEpisode(const std::string& run, const EpisodeRecord& episode) {
  constexpr const char* kMethod = "AddEpisode";
  const std::string subject = CheckEpisodeKey(kMethod, run, episode);
  switch (episode.reason) {
    case EpisodeStatus::kSuccess:
    case EpisodeStatus::kHorizon:
    case EpisodeStatus::kLeftWorkspace:
    case EpisodeStatus::kSimulationError:
      break;
    case EpisodeStatus::kAborted:
      Refuse(kMethod, subject,
             "reason 'aborted' is not a counted end reason; an aborted attempt goes to "
             "AddAbortedEpisode");
    default:
      Refuse(kMethod, subject,
             "reason " + std::to_string(static_cast<int>(episode.reason)) +
                 " is not an end reason (success, horizon, left_workspace, simulation_error)");
  }
  if (!std::isfinite(episode.final_progress)) {
    Refuse(kMethod, subject, "final_progress = " + Number(episode.final_progress) + " is not finite");
  }
  RequireMeasuredProgress(kMethod, subject, episode.measured_progress);
  RequireDuration(kMethod, subject, episode.duration_seconds);
  if (episode.positions.size() != 0 && episode.positions.cols() != 3) {
    Refuse(kMethod, subject,
           "positions are " + std::to_string(episode.positions.rows()) + " x " +
               std::to_string(episode.positions.cols()) + ", not N x 3");
  }
  RequireFiniteEntries(kMethod, subject, "positions", episode.positions);
  DoAddEpisode(run, episode);
}

void TrialStore::AddAbortedEpisode(const std::string& run, const EpisodeRecord& episode) {
  constexpr const char* kMethod = "AddAbortedEpisode";
  const std::string subject = CheckEpisodeKey(kMethod, run, episode);
  if (episode.reason != EpisodeStatus::kAborted) {
    Refuse(kMethod, subject,
           "reason '" + std::string(ToString(episode.reason)) +
               "' is not 'aborted' (a counted episode goes to AddEpisode)");
  }
  if (std::isinf(episode.final_progress)) {
    Refuse(kMethod, subject, "final_progress = " + Number(episode.final_progress) + " is infinite");
  }
  RequireMeasuredProgress(kMethod, subject, episode.measured_progress);
  RequireDuration(kMethod, subject, episode.duration_seconds);
  if (episode.positions.size() != 0) {
    Refuse(kMethod, subject, "an aborted episode keeps no positions");
  }
  DoAddAbortedEpisode(run, episode);
}

void TrialStore::CheckAbortedEpisodeNotStored(const std::string& run,
                                              const EpisodeRecord& episode, bool stored) {
  if (stored) {
    Refuse("AddAbortedEpisode", EpisodeSubject(run, episode),
           "the episode is stored already; an attempt after its result is not an abort");
  }
}

void TrialStore::CheckEpisodeFitsOwner(const std::string& run, const EpisodeRecord& episode,
                                       int planned) {
  if (episode.index >= planned) {
    Refuse("AddEpisode", EpisodeSubject(run, episode),
           "index must be below the " + std::to_string(planned) + " episodes planned");
  }
}

void TrialStore::CheckTrialCompletable(const std::string& run, int number, int successes,
                                       TrialStatus stored_status, int stored_episodes) {
  RequireCompletable("CompleteTrial", RecordSubject(run, "trial", number),
                     stored_status == TrialStatus::kPending, ToString(stored_status), successes,
                     stored_episodes);
}

void TrialStore::CheckEvaluationCompletable(const std::string& run, int number, int successes,
                                            EvaluationStatus stored_status,
                                            int stored_episodes) {
  RequireCompletable("CompleteEvaluation", RecordSubject(run, "evaluation", number),
                     stored_status == EvaluationStatus::kPending, ToString(stored_status),
                     successes, stored_episodes);
}

bool IsValidRunName(std::string_view name) {
  if (name.empty() || name.size() > 64) return false;
  for (const char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '.' || c == '-';
    if (!ok) return false;
  }
  return true;
}

}  // namespace boptgmm
