#include <cmath>
#include <string>
#include <string_view>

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

void TrialStore::CreateRun(const RunDefinition& run) {
  if (!IsValidRunName(run.name)) {
    throw InvalidArgument("TrialStore::CreateRun: run name '" + run.name +
                          "' is invalid (1-64 characters of A-Z a-z 0-9 _ . -)");
  }
  if (run.configuration.empty()) {
    throw InvalidArgument("TrialStore::CreateRun: run '" + run.name + "' has no configuration");
  }
  if (!run.base_policy) {
    throw InvalidArgument("TrialStore::CreateRun: run '" + run.name + "' has no base policy");
  }
  DoCreateRun(run);
}

void TrialStore::CompleteTrial(const std::string& run, int number, int successes, double cost) {
  // NaN is the cost of a trial told as failed because no episode counted
  // (TrialFate::kUnscored), which has no successes.
  if (successes < 0 || std::isinf(cost) || (std::isnan(cost) && successes != 0)) {
    throw InvalidArgument("TrialStore::CompleteTrial: run '" + run + "' trial " +
                          std::to_string(number) + ": successes = " + std::to_string(successes) +
                          ", cost = " + std::to_string(cost) +
                          " (need successes >= 0 and a finite cost, or NaN with no successes)");
  }
  DoCompleteTrial(run, number, successes, cost);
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
