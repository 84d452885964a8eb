// JSON renderings of run listings and reports. nlohmann writes doubles in
// their shortest round-trip form and NaN as null, which is what exact
// comparison of two runs needs.

#include <cmath>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "boptgmm/adapters/report/report_formats.h"

namespace boptgmm {
namespace {

// Insertion-ordered so that a document reads top-down like the table.
using Json = nlohmann::ordered_json;

constexpr const char* kReportFormat = "bopt-gmm-report";
constexpr const char* kListingFormat = "bopt-gmm-runs";
constexpr int kVersion = 1;

Json Number(double value) { return std::isfinite(value) ? Json(value) : Json(nullptr); }

template <typename T>
Json Optional(const std::optional<T>& value) {
  return value ? Json(*value) : Json(nullptr);
}

Json Vector(const Eigen::VectorXd& values) {
  Json array = Json::array();
  for (Eigen::Index i = 0; i < values.size(); ++i) array.push_back(Number(values(i)));
  return array;
}

Json Interval(const ProportionInterval& interval) {
  return Json{{"low", Number(interval.low)}, {"high", Number(interval.high)}};
}

Json Counts(const TrialCounts& trials) {
  return Json{{"complete", trials.complete},
              {"invalid", trials.invalid},
              {"pending", trials.pending},
              {"total", trials.total()}};
}

// Adds `<prefix>_success`, `_successes`, `_episodes` and `_interval`, all
// null when the estimate is absent.
void AddEstimate(Json& object, const std::string& prefix,
                 const std::optional<SuccessEstimate>& estimate) {
  object[prefix + "_success"] = estimate ? Number(estimate->rate) : Json(nullptr);
  object[prefix + "_successes"] = estimate ? Json(estimate->successes) : Json(nullptr);
  object[prefix + "_episodes"] = estimate ? Json(estimate->episodes) : Json(nullptr);
  object[prefix + "_interval"] = estimate ? Interval(estimate->interval) : Json(nullptr);
}

Json Summary(const RunReport& r) {
  Json s;
  s["status"] = r.StatusText();
  AddEstimate(s, "base", r.base);
  const std::optional<SuccessEstimate> incumbent =
      r.incumbent ? std::optional<SuccessEstimate>(r.incumbent->success) : std::nullopt;
  AddEstimate(s, "incumbent", incumbent);
  s["incumbent_evaluation"] = r.incumbent ? Json(r.incumbent->evaluation) : Json(nullptr);
  s["incumbent_trial"] = r.incumbent ? Json(r.incumbent->trial) : Json(nullptr);
  s["incumbent_update"] = r.incumbent ? Vector(r.incumbent->update) : Json(nullptr);
  s["episodes_to_80"] = Optional(r.episodes_to_80);
  s["training_episodes"] = r.training_episodes;
  s["training_budget"] = Optional(r.training_budget);
  s["progress"] = r.Progress() ? Number(*r.Progress()) : Json(nullptr);
  s["eval_episodes"] = Optional(r.eval_episodes);
  s["deep_eval_episodes"] = Optional(r.deep_eval_episodes);
  s["trials"] = Counts(r.trials);
  s["evaluations"] = r.evaluations;
  s["evaluations_complete"] = r.evaluations_complete;
  s["aborted_episodes"] = r.aborted_episodes;
  s["sensed_episodes"] = r.sensed_episodes;
  s["wall_seconds"] = Number(r.wall_seconds);
  return s;
}

Json Trial(const TrialRecord& t) {
  Json j;
  j["number"] = t.number;
  j["update"] = Vector(t.update);
  j["successes"] = t.successes;
  j["episodes"] = t.episodes;
  j["status"] = std::string(ToString(t.status));
  j["cost"] = Number(t.cost);
  j["message"] = t.message;
  return j;
}

Json Evaluation(const EvaluationRecord& e) {
  Json j;
  j["number"] = e.number;
  j["trial"] = e.trial;
  j["training_episodes"] = e.training_episodes;
  j["successes"] = e.successes;
  j["episodes"] = e.episodes;
  j["status"] = std::string(ToString(e.status));
  j["update"] = Vector(e.update);
  return j;
}

Json CurvePointJson(const CurvePoint& p) {
  Json j;
  j["evaluation"] = p.evaluation;
  j["trial"] = p.trial;
  j["training_episodes"] = p.training_episodes;
  j["successes"] = p.success.successes;
  j["episodes"] = p.success.episodes;
  j["success"] = Number(p.success.rate);
  j["interval"] = Interval(p.success.interval);
  return j;
}

Json Run(const RunReport& r) {
  Json j;
  j["name"] = r.name;
  j["kind"] = r.kind;
  j["task"] = r.task;
  j["update"] = r.update;
  j["seed"] = r.seed;
  j["stored_status"] = std::string(ToString(r.status));
  j["locked"] = r.locked;
  j["status_message"] = r.status_message;
  j["created_utc"] = r.created_utc;
  j["updated_utc"] = r.updated_utc;
  j["software_version"] = r.software_version;
  Json configuration = Json::object();
  for (const auto& [key, value] : r.configuration) configuration[key] = value;
  j["configuration"] = std::move(configuration);
  j["summary"] = Summary(r);
  j["curve"] = Json::array();
  for (const CurvePoint& p : r.curve) j["curve"].push_back(CurvePointJson(p));
  j["trials"] = Json::array();
  for (const TrialRecord& t : r.trial_records) j["trials"].push_back(Trial(t));
  j["evaluations"] = Json::array();
  for (const EvaluationRecord& e : r.evaluation_records) j["evaluations"].push_back(Evaluation(e));
  return j;
}

Json Listing(const RunListing& run) {
  Json j;
  j["name"] = run.name;
  j["kind"] = run.kind;
  j["task"] = run.task;
  j["status"] = run.status;
  j["training_episodes"] = run.training_episodes;
  j["training_budget"] = Optional(run.training_budget);
  j["progress"] = run.progress ? Number(*run.progress) : Json(nullptr);
  j["trials"] = Counts(run.trials);
  AddEstimate(j, "incumbent", run.incumbent_success);
  j["incumbent_evaluation"] =
      run.incumbent_success ? Json(run.incumbent_evaluation) : Json(nullptr);
  return j;
}

}  // namespace

// Stored messages may hold bytes that are not UTF-8 (an environment's error
// text); they are replaced rather than failing the whole report.
std::string RenderReportJson(const std::vector<RunReport>& reports) {
  Json document;
  document["format"] = kReportFormat;
  document["version"] = kVersion;
  document["runs"] = Json::array();
  for (const RunReport& r : reports) document["runs"].push_back(Run(r));
  return document.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
}

std::string RenderRunListingJson(const std::vector<RunListing>& runs) {
  Json document;
  document["format"] = kListingFormat;
  document["version"] = kVersion;
  document["runs"] = Json::array();
  for (const RunListing& run : runs) document["runs"].push_back(Listing(run));
  return document.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
}

}  // namespace boptgmm
