#include "boptgmm/application/report_runs.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>
#include <string_view>
#include <utility>

#include "boptgmm/domain/errors.h"

namespace boptgmm {
namespace {

// The configuration's value for `key`, or nullptr.
const std::string* FindEntry(const RunConfiguration& configuration, std::string_view key) {
  for (const auto& [name, value] : configuration) {
    if (name == key) return &value;
  }
  return nullptr;
}

std::string EntryOrEmpty(const RunConfiguration& configuration, std::string_view key) {
  const std::string* value = FindEntry(configuration, key);
  return value ? *value : std::string();
}

// A whole-text integer ≥ `minimum`; anything else (absent, "8.5", "x") is
// treated as unknown rather than an error, since reports must read old runs
// whatever their configuration holds.
std::optional<int> IntegerEntry(const RunConfiguration& configuration, std::string_view key,
                                int minimum) {
  const std::string* text = FindEntry(configuration, key);
  if (text == nullptr || text->empty()) return std::nullopt;
  int value = 0;
  const char* end = text->data() + text->size();
  const auto [ptr, ec] = std::from_chars(text->data(), end, value);
  if (ec != std::errc() || ptr != end || value < minimum) return std::nullopt;
  return value;
}

// Whether successes / episodes ≥ 0.8, in integers so that exactly 80 % counts
// whatever the rounding of 0.8.
bool ReachesTarget(const SuccessEstimate& success) {
  static_assert(kReportTargetSuccess == 0.8, "ReachesTarget compares 5·s ≥ 4·n");
  return success.episodes > 0 &&
         5LL * success.successes >= 4LL * static_cast<long long>(success.episodes);
}

std::string JoinNames(const std::vector<RunRecord>& runs) {
  if (runs.empty()) return "none";
  std::string names;
  for (const RunRecord& run : runs) {
    if (!names.empty()) names += ", ";
    names += run.definition.name;
  }
  return names;
}

}  // namespace

SuccessEstimate EstimateSuccess(int successes, int episodes) {
  SuccessEstimate estimate;
  estimate.successes = successes;
  estimate.episodes = episodes;
  // WilsonInterval checks the counts and names them when they are inconsistent.
  estimate.interval = WilsonInterval(successes, episodes);
  estimate.rate = episodes > 0 ? static_cast<double>(successes) / episodes : 0.0;
  return estimate;
}

std::string RunReport::StatusText() const {
  if (status == RunStatus::kRunning) return locked ? "running" : "stopped unexpectedly";
  return std::string(ToString(status));
}

std::optional<double> RunReport::Progress() const {
  if (!training_budget) return std::nullopt;
  return static_cast<double>(training_episodes) / *training_budget;
}

RunReport MakeRunReport(const RunHistory& history, bool locked) {
  const RunRecord& run = history.run;
  const RunDefinition& definition = run.definition;
  RunReport report;

  // Identity and configuration.
  report.name = definition.name;
  report.kind = definition.kind;
  report.status = run.status;
  report.locked = locked;
  report.status_message = run.status_message;
  report.seed = definition.seed;
  report.created_utc = definition.created_utc;
  report.updated_utc = run.updated_utc;
  report.software_version = definition.software_version;
  report.configuration = definition.configuration;
  report.task = EntryOrEmpty(definition.configuration, "task");
  report.update = EntryOrEmpty(definition.configuration, "update");
  report.training_budget = IntegerEntry(definition.configuration, "episodes", 1);
  report.eval_episodes = IntegerEntry(definition.configuration, "eval_episodes", 0);
  report.deep_eval_episodes = IntegerEntry(definition.configuration, "deep_eval_episodes", 0);
  // Runs spend whole trials only (OptimizeSettings::max_trials), so 500
  // episodes of 8 per trial are a budget of 496.
  if (report.training_budget && report.eval_episodes && *report.eval_episodes > 0) {
    report.training_budget = *report.training_budget / *report.eval_episodes * *report.eval_episodes;
  }
  report.wall_seconds = run.wall_seconds;
  report.aborted_episodes = static_cast<int>(history.aborted.size());

  // Trials and the training budget they consume.
  for (const TrialRecord& trial : history.trials) {
    switch (trial.status) {
      case TrialStatus::kComplete: ++report.trials.complete; break;
      case TrialStatus::kInvalid: ++report.trials.invalid; break;
      case TrialStatus::kPending: ++report.trials.pending; break;
    }
  }
  for (const EpisodeRecord& episode : history.episodes) {
    if (episode.set == EpisodeSet::kTraining) ++report.training_episodes;
    if (!std::isnan(episode.measured_progress)) ++report.sensed_episodes;
  }

  // Deep evaluations: the curve, the base, the incumbent and the first to 80 %.
  report.evaluations = static_cast<int>(history.evaluations.size());
  for (const EvaluationRecord& evaluation : history.evaluations) {
    if (evaluation.status != EvaluationStatus::kComplete) continue;
    ++report.evaluations_complete;
    CurvePoint point;
    point.evaluation = evaluation.number;
    point.trial = evaluation.trial;
    point.training_episodes = evaluation.training_episodes;
    point.success = EstimateSuccess(evaluation.successes, evaluation.episodes);
    report.curve.push_back(point);

    if (evaluation.number == 0) report.base = point.success;
    if (!report.episodes_to_80 && ReachesTarget(point.success)) {
      report.episodes_to_80 = point.training_episodes;
    }
    // Evaluations come in number order, so the last one seen is the latest.
    if (evaluation.number >= 1 || !report.incumbent) {
      IncumbentSummary incumbent;
      incumbent.evaluation = evaluation.number;
      incumbent.trial = evaluation.trial;
      incumbent.update = evaluation.update;
      incumbent.training_episodes = evaluation.training_episodes;
      incumbent.success = point.success;
      report.incumbent = std::move(incumbent);
    }
  }
  report.trial_records = history.trials;
  report.evaluation_records = history.evaluations;
  return report;
}

RunListing MakeRunListing(const RunReport& report) {
  RunListing listing;
  listing.name = report.name;
  listing.kind = report.kind;
  listing.status = report.StatusText();
  listing.task = report.task;
  listing.training_episodes = report.training_episodes;
  listing.training_budget = report.training_budget;
  listing.progress = report.Progress();
  listing.trials = report.trials;
  if (report.incumbent) {
    listing.incumbent_success = report.incumbent->success;
    listing.incumbent_evaluation = report.incumbent->evaluation;
  }
  return listing;
}

std::vector<RunReport> ReportRuns(TrialStoreReader& store, const std::vector<std::string>& names) {
  const std::vector<RunRecord> runs = store.ListRuns();
  // A name given twice is reported once, at its first place.
  std::vector<std::string> wanted;
  for (const std::string& name : names) {
    if (std::find(wanted.begin(), wanted.end(), name) == wanted.end()) wanted.push_back(name);
  }
  if (wanted.empty()) {
    for (const RunRecord& run : runs) wanted.push_back(run.definition.name);
  }
  // Check every name before loading anything, so a typo fails fast.
  for (const std::string& name : wanted) {
    bool known = false;
    for (const RunRecord& run : runs) known = known || run.definition.name == name;
    if (!known) {
      throw TrialStoreError(TrialStoreError::Kind::kNotFound,
                            store.Describe() + ": no run named '" + name +
                                "' (known runs: " + JoinNames(runs) + ")");
    }
  }
  std::vector<RunReport> reports;
  reports.reserve(wanted.size());
  for (const std::string& name : wanted) {
    const bool locked = store.IsRunLocked(name);
    reports.push_back(MakeRunReport(store.LoadHistory(name), locked));
  }
  return reports;
}

std::vector<RunListing> ListRuns(TrialStoreReader& store) {
  std::vector<RunListing> listings;
  for (const RunReport& report : ReportRuns(store, {})) {
    listings.push_back(MakeRunListing(report));
  }
  return listings;
}

}  // namespace boptgmm
