// Table and CSV renderings of run listings and reports.

#include <string>
#include <vector>

#include "boptgmm/adapters/report/report_formats.h"
#include "report_text.h"

namespace boptgmm {
namespace {

using report_text::Align;
using report_text::Exact;
using report_text::Fixed;
using report_text::Percent;
using report_text::PercentWithInterval;

std::string OrDash(const std::string& text) { return text.empty() ? "-" : text; }

std::string OptionalInteger(const std::optional<int>& value) {
  return value ? std::to_string(*value) : std::string();
}

// "60/100 (60 %)", or just "60" when the budget is unknown.
std::string ProgressCell(int episodes, const std::optional<int>& budget,
                         const std::optional<double>& progress) {
  if (!budget || !progress) return std::to_string(episodes);
  return std::to_string(episodes) + "/" + std::to_string(*budget) + " (" +
         Fixed(100.0 * *progress, 0) + " %)";
}

// "7", or "7 (1 invalid, 1 pending)".
std::string TrialsCell(const TrialCounts& trials) {
  std::string cell = std::to_string(trials.total());
  std::string detail;
  if (trials.invalid > 0) detail += std::to_string(trials.invalid) + " invalid";
  if (trials.pending > 0) {
    if (!detail.empty()) detail += ", ";
    detail += std::to_string(trials.pending) + " pending";
  }
  return detail.empty() ? cell : cell + " (" + detail + ")";
}

// Seconds as "42.0 s", "12 min 5 s" or "2 h 03 min": a wall time is read, not computed with.
std::string WallCell(double seconds) {
  if (!(seconds >= 0.0)) return "-";
  if (seconds < 60.0) return Fixed(seconds, 1) + " s";
  const long long whole = static_cast<long long>(seconds + 0.5);
  if (whole < 3600) return std::to_string(whole / 60) + " min " + std::to_string(whole % 60) + " s";
  const long long minutes = (whole % 3600) / 60;
  return std::to_string(whole / 3600) + " h " + (minutes < 10 ? "0" : "") +
         std::to_string(minutes) + " min";
}

std::string EvaluationLabel(int evaluation) {
  return evaluation == 0 ? "base" : "eval " + std::to_string(evaluation);
}

}  // namespace

std::string RenderRunListingTable(const std::vector<RunListing>& runs) {
  std::vector<std::vector<std::string>> rows;
  for (const RunListing& run : runs) {
    std::string incumbent = "-";
    if (run.incumbent_success) {
      incumbent = Percent(run.incumbent_success->rate) + " (" +
                  EvaluationLabel(run.incumbent_evaluation) + ")";
    }
    rows.push_back({run.name, OrDash(run.kind), OrDash(run.task), run.status,
                    ProgressCell(run.training_episodes, run.training_budget, run.progress),
                    TrialsCell(run.trials), incumbent});
  }
  return report_text::AlignedTable(
      {"RUN", "KIND", "TASK", "STATUS", "EPISODES", "TRIALS", "INCUMBENT"},
      {Align::kLeft, Align::kLeft, Align::kLeft, Align::kLeft, Align::kRight, Align::kLeft,
       Align::kRight},
      rows);
}

std::string RenderRunListingCsv(const std::vector<RunListing>& runs) {
  std::string csv = report_text::CsvRow(
      {"name", "kind", "task", "status", "training_episodes", "training_budget", "progress",
       "trials", "trials_complete", "trials_invalid", "trials_pending", "incumbent_evaluation",
       "incumbent_successes", "incumbent_episodes", "incumbent_success", "incumbent_low",
       "incumbent_high"});
  for (const RunListing& run : runs) {
    const std::optional<SuccessEstimate>& s = run.incumbent_success;
    csv += report_text::CsvRow(
        {run.name, run.kind, run.task, run.status, std::to_string(run.training_episodes),
         OptionalInteger(run.training_budget), run.progress ? Exact(*run.progress) : "",
         std::to_string(run.trials.total()), std::to_string(run.trials.complete),
         std::to_string(run.trials.invalid), std::to_string(run.trials.pending),
         s ? std::to_string(run.incumbent_evaluation) : "",
         s ? std::to_string(s->successes) : "", s ? std::to_string(s->episodes) : "",
         s ? Exact(s->rate) : "", s ? Exact(s->interval.low) : "",
         s ? Exact(s->interval.high) : ""});
  }
  return csv;
}

std::string RenderReportTable(const std::vector<RunReport>& reports) {
  std::vector<std::vector<std::string>> rows;
  for (const RunReport& r : reports) {
    rows.push_back(
        {r.name, OrDash(r.task), OrDash(r.update), std::to_string(r.seed), r.StatusText(),
         r.base ? PercentWithInterval(*r.base) : "-",
         r.incumbent ? PercentWithInterval(r.incumbent->success) : "-",
         r.episodes_to_80 ? std::to_string(*r.episodes_to_80) : "never",
         ProgressCell(r.training_episodes, r.training_budget, r.Progress()), TrialsCell(r.trials),
         std::to_string(r.evaluations_complete), WallCell(r.wall_seconds)});
  }
  std::string text = report_text::AlignedTable(
      {"RUN", "TASK", "UPDATE", "SEED", "STATUS", "BASE (95 % CI)", "INCUMBENT (95 % CI)",
       "TO 80 %", "EPISODES", "TRIALS", "EVALS", "WALL"},
      {Align::kLeft, Align::kLeft, Align::kLeft, Align::kRight, Align::kLeft, Align::kRight,
       Align::kRight, Align::kRight, Align::kRight, Align::kLeft, Align::kRight, Align::kRight},
      rows);

  // Each run's learning curve below the summary, in the order of the table.
  for (const RunReport& r : reports) {
    text += "\n" + r.name + ": ";
    if (r.curve.empty()) {
      text += "no complete deep evaluation yet\n";
    } else {
      text += "deep evaluations (held-out episodes; the incumbent holds until replaced)\n";
      std::vector<std::vector<std::string>> curve_rows;
      for (const CurvePoint& p : r.curve) {
        curve_rows.push_back({EvaluationLabel(p.evaluation),
                              p.trial < 0 ? "-" : std::to_string(p.trial),
                              std::to_string(p.training_episodes),
                              std::to_string(p.success.successes) + "/" +
                                  std::to_string(p.success.episodes),
                              PercentWithInterval(p.success)});
      }
      std::string curve = report_text::AlignedTable(
          {"EVALUATION", "AFTER TRIAL", "TRAINING EPISODES", "SUCCESSES", "SUCCESS (95 % CI)"},
          {Align::kLeft, Align::kRight, Align::kRight, Align::kRight, Align::kRight},
          curve_rows);
      // Indent the curve under its run name.
      std::size_t start = 0;
      while (start < curve.size()) {
        const std::size_t end = curve.find('\n', start);
        text += "  " + curve.substr(start, end - start + 1);
        start = end + 1;
      }
    }
    if (!r.status_message.empty()) text += "  stopped: " + r.status_message + "\n";
  }
  return text;
}

std::string RenderReportCsv(const std::vector<RunReport>& reports) {
  std::string csv = report_text::CsvRow(
      {"name", "kind", "task", "update", "seed", "status", "status_message", "base_successes",
       "base_episodes", "base_success", "base_low", "base_high", "incumbent_evaluation",
       "incumbent_trial", "incumbent_successes", "incumbent_episodes", "incumbent_success",
       "incumbent_low", "incumbent_high", "incumbent_update", "episodes_to_80",
       "training_episodes", "training_budget", "trials_complete", "trials_invalid",
       "trials_pending", "evaluations", "evaluations_complete", "wall_seconds", "created_utc",
       "aborted_episodes", "sensed_episodes"});
  for (const RunReport& r : reports) {
    const std::optional<SuccessEstimate>& b = r.base;
    const std::optional<IncumbentSummary>& i = r.incumbent;
    csv += report_text::CsvRow(
        {r.name, r.kind, r.task, r.update, std::to_string(r.seed), r.StatusText(),
         r.status_message, b ? std::to_string(b->successes) : "",
         b ? std::to_string(b->episodes) : "", b ? Exact(b->rate) : "",
         b ? Exact(b->interval.low) : "", b ? Exact(b->interval.high) : "",
         i ? std::to_string(i->evaluation) : "", i ? std::to_string(i->trial) : "",
         i ? std::to_string(i->success.successes) : "",
         i ? std::to_string(i->success.episodes) : "", i ? Exact(i->success.rate) : "",
         i ? Exact(i->success.interval.low) : "", i ? Exact(i->success.interval.high) : "",
         i ? report_text::JoinExact(i->update) : "", OptionalInteger(r.episodes_to_80),
         std::to_string(r.training_episodes), OptionalInteger(r.training_budget),
         std::to_string(r.trials.complete), std::to_string(r.trials.invalid),
         std::to_string(r.trials.pending), std::to_string(r.evaluations),
         std::to_string(r.evaluations_complete), Exact(r.wall_seconds), r.created_utc,
         std::to_string(r.aborted_episodes), std::to_string(r.sensed_episodes)});
  }
  return csv;
}

}  // namespace boptgmm
