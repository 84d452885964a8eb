// The report renderings: RFC 4180 CSV quoting, JSON that reads back with the
// exact numbers, aligned tables, and a well-formed SVG learning curve whose
// points land on the computed pixels.

#include <cstdio>
#include <set>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "boptgmm/adapters/report/report_formats.h"
#include "boptgmm/application/report_runs.h"
#include "boptgmm/domain/errors.h"

namespace boptgmm {
namespace {

EvaluationRecord Evaluation(int number, int trial, int training_episodes, int successes,
                            int episodes = 50,
                            EvaluationStatus status = EvaluationStatus::kComplete) {
  EvaluationRecord e;
  e.number = number;
  e.trial = trial;
  e.training_episodes = training_episodes;
  e.successes = successes;
  e.episodes = episodes;
  e.status = status;
  if (number > 0) e.update = Eigen::Vector2d(0.1 + 0.2, -1.0 / 3.0);
  return e;
}

TrialRecord Trial(int number, TrialStatus status, int successes, double cost) {
  TrialRecord t;
  t.number = number;
  t.update = Eigen::Vector2d(0.1 * number + 0.2, 1e-300);
  t.status = status;
  t.episodes = 10;
  t.successes = successes;
  t.cost = cost;
  return t;
}

void AddTrainingEpisodes(RunHistory* history, int trial, int count) {
  for (int i = 0; i < count; ++i) {
    EpisodeRecord e;
    e.set = EpisodeSet::kTraining;
    e.owner = trial;
    e.index = i;
    e.reason = EpisodeStatus::kSuccess;
    history->episodes.push_back(e);
  }
}

// Run "drawer-a": budget 100, base 20/50 at 0, incumbents 41/50 at 30 and
// 45/50 at 50, 60 training episodes stored, a pending trial.
RunReport ReachingRun() {
  RunHistory h;
  h.run.definition.name = "drawer-a";
  h.run.definition.kind = "bopt";
  h.run.definition.seed = 18446744073709551615ULL;
  h.run.definition.configuration = {{"task", "drawer"}, {"update", "weights+eig"},
                                    {"episodes", "100"}};
  h.run.status = RunStatus::kFinished;
  h.run.wall_seconds = 0.1 + 0.7;
  for (int t = 0; t < 5; ++t) {
    h.trials.push_back(Trial(t, TrialStatus::kComplete, 4 + t, 1.0 - (4 + t) / 10.0));
    AddTrainingEpisodes(&h, t, 10);
  }
  h.trials.push_back(Trial(5, TrialStatus::kPending, 0, std::nan("")));
  AddTrainingEpisodes(&h, 5, 10);
  h.evaluations = {Evaluation(0, -1, 0, 20), Evaluation(1, 2, 30, 41), Evaluation(2, 4, 50, 45)};
  // A success sensor judged trial 5's episodes; an aborted attempt counts
  // for nothing.
  for (EpisodeRecord& e : h.episodes) {
    if (e.owner == 5) e.measured_progress = 0.125 * e.index;
  }
  h.aborted.resize(1);
  h.aborted[0].measured_progress = 0.5;
  return MakeRunReport(h, false);
}

// Run "door-b": never reaches 80 %; stopped with a message that needs quoting.
RunReport StuckRun() {
  RunHistory h;
  h.run.definition.name = "door-b";
  h.run.definition.kind = "online-gmm";
  h.run.definition.seed = 3;
  h.run.definition.configuration = {{"task", "door"}, {"episodes", "100"}};
  h.run.status = RunStatus::kInterrupted;
  h.run.status_message = "stopped: \"disk, full\"\nretry";
  h.trials.push_back(Trial(0, TrialStatus::kInvalid, 0, 1.0));
  h.evaluations = {Evaluation(0, -1, 0, 25), Evaluation(1, 0, 0, 30, 50, EvaluationStatus::kPending)};
  return MakeRunReport(h, false);
}

// A minimal RFC 4180 reader: rows of fields, quotes and line breaks inside quotes.
std::vector<std::vector<std::string>> ParseCsv(const std::string& text) {
  std::vector<std::vector<std::string>> rows(1);
  std::string field;
  bool quoted = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      rows.back().push_back(field);
      field.clear();
    } else if (c == '\n') {
      rows.back().push_back(field);
      field.clear();
      rows.emplace_back();
    } else {
      field += c;
    }
  }
  if (rows.back().empty()) rows.pop_back();
  return rows;
}

// Checks XML well-formedness as far as the plot needs: one root element,
// every tag closed in order, attribute values quoted without '<', and only
// the five predefined entities. Returns an empty string or the first problem.
std::string XmlProblem(const std::string& xml, std::multiset<std::string>* elements) {
  std::vector<std::string> open;
  int roots = 0;
  const auto check_entities = [](const std::string& text) {
    for (std::size_t i = text.find('&'); i != std::string::npos; i = text.find('&', i + 1)) {
      bool known = false;
      for (const char* entity : {"&amp;", "&lt;", "&gt;", "&quot;", "&apos;"}) {
        known = known || text.compare(i, std::string(entity).size(), entity) == 0;
      }
      if (!known) return false;
    }
    return true;
  };
  std::size_t i = 0;
  while (i < xml.size()) {
    const std::size_t lt = xml.find('<', i);
    const std::string text = xml.substr(i, lt == std::string::npos ? std::string::npos : lt - i);
    if (!check_entities(text)) return "bad entity in text '" + text + "'";
    if (lt == std::string::npos) break;
    if (open.empty() && text.find_first_not_of(" \n") != std::string::npos) {
      return "text outside the root: '" + text + "'";
    }
    if (xml.compare(lt, 2, "<?") == 0) {
      const std::size_t end = xml.find("?>", lt);
      if (end == std::string::npos || lt != 0) return "bad XML declaration";
      i = end + 2;
      continue;
    }
    const std::size_t gt = xml.find('>', lt);
    if (gt == std::string::npos) return "unterminated tag";
    std::string tag = xml.substr(lt + 1, gt - lt - 1);
    if (tag.find('<') != std::string::npos) return "'<' inside tag " + tag;
    if (tag[0] == '/') {
      const std::string name = tag.substr(1);
      if (open.empty() || open.back() != name) return "closing " + name + " out of order";
      open.pop_back();
    } else {
      const bool self_closing = tag.back() == '/';
      if (self_closing) tag.pop_back();
      const std::string name = tag.substr(0, tag.find_first_of(" \n"));
      // Attributes: name="value" pairs.
      std::size_t a = name.size();
      while (true) {
        a = tag.find_first_not_of(" \n", a);
        if (a == std::string::npos) break;
        const std::size_t eq = tag.find('=', a);
        if (eq == std::string::npos || tag[eq + 1] != '"') return "unquoted attribute in " + tag;
        const std::size_t close = tag.find('"', eq + 2);
        if (close == std::string::npos) return "unterminated attribute in " + tag;
        if (!check_entities(tag.substr(eq + 2, close - eq - 2))) return "bad entity in " + tag;
        a = close + 1;
      }
      if (open.empty()) ++roots;
      elements->insert(name);
      if (!self_closing) open.push_back(name);
    }
    i = gt + 1;
  }
  if (!open.empty()) return "unclosed <" + open.back() + ">";
  if (roots != 1) return std::to_string(roots) + " root elements";
  return "";
}

std::string TwoDecimals(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.2f", value);
  return buffer;
}

}  // namespace

TEST_CASE("report CSV quotes as RFC 4180 says and keeps exact numbers",
          "[adapters][report][csv]") {
  const std::vector<RunReport> reports = {ReachingRun(), StuckRun()};
  const std::string csv = RenderReportCsv(reports);
  // The message's quotes are doubled and the field enclosed, line break included.
  CHECK(csv.find(",\"stopped: \"\"disk, full\"\"\nretry\",") != std::string::npos);

  const auto rows = ParseCsv(csv);
  REQUIRE(rows.size() == 3);
  const std::vector<std::string>& header = rows[0];
  REQUIRE(rows[1].size() == header.size());
  REQUIRE(rows[2].size() == header.size());
  const auto cell = [&](int row, const std::string& column) {
    for (std::size_t c = 0; c < header.size(); ++c) {
      if (header[c] == column) return rows[row][c];
    }
    FAIL("no column " << column);
    return std::string();
  };
  CHECK(cell(1, "name") == "drawer-a");
  CHECK(cell(1, "seed") == "18446744073709551615");
  CHECK(cell(1, "base_success") == "0.4");
  CHECK(std::stod(cell(1, "base_low")) == WilsonInterval(20, 50).low);
  CHECK(std::stod(cell(1, "incumbent_high")) == WilsonInterval(45, 50).high);
  CHECK(cell(1, "incumbent_update") == "0.30000000000000004 -0.3333333333333333");
  CHECK(cell(1, "episodes_to_80") == "30");
  CHECK(cell(1, "training_episodes") == "60");
  CHECK(cell(1, "trials_pending") == "1");
  CHECK(std::stod(cell(1, "wall_seconds")) == 0.1 + 0.7);
  CHECK(cell(2, "status_message") == "stopped: \"disk, full\"\nretry");
  CHECK(cell(2, "episodes_to_80").empty());
  CHECK(cell(2, "incumbent_evaluation") == "0");
  CHECK(cell(2, "trials_invalid") == "1");
  CHECK(cell(1, "aborted_episodes") == "1");
  CHECK(cell(1, "sensed_episodes") == "10");
  CHECK(cell(2, "sensed_episodes") == "0");
}

TEST_CASE("listing CSV has one row per run", "[adapters][report][csv]") {
  const std::vector<RunListing> runs = {MakeRunListing(ReachingRun()),
                                        MakeRunListing(StuckRun())};
  const auto rows = ParseCsv(RenderRunListingCsv(runs));
  REQUIRE(rows.size() == 3);
  CHECK(rows[0][0] == "name");
  CHECK(rows[1][0] == "drawer-a");
  CHECK(rows[1][3] == "finished");
  CHECK(rows[1][4] == "60");
  CHECK(rows[1][5] == "100");
  CHECK(rows[1][6] == "0.6");
  CHECK(rows[2][0] == "door-b");
  CHECK(rows[2][3] == "interrupted");
  CHECK(rows[2][6] == "0");
}

TEST_CASE("report JSON reads back with the exact numbers", "[adapters][report][json]") {
  const std::vector<RunReport> reports = {ReachingRun(), StuckRun()};
  const nlohmann::json doc = nlohmann::json::parse(RenderReportJson(reports));
  CHECK(doc["format"] == "bopt-gmm-report");
  CHECK(doc["version"] == 1);
  REQUIRE(doc["runs"].size() == 2);

  const nlohmann::json& a = doc["runs"][0];
  CHECK(a["name"] == "drawer-a");
  CHECK(a["seed"].get<std::uint64_t>() == 18446744073709551615ULL);
  CHECK(a["configuration"]["update"] == "weights+eig");
  const nlohmann::json& s = a["summary"];
  CHECK(s["status"] == "finished");
  CHECK(s["base_success"].get<double>() == 0.4);
  CHECK(s["base_interval"]["low"].get<double>() == WilsonInterval(20, 50).low);
  CHECK(s["base_interval"]["high"].get<double>() == WilsonInterval(20, 50).high);
  CHECK(s["incumbent_success"].get<double>() == 0.9);
  CHECK(s["incumbent_interval"]["low"].get<double>() == WilsonInterval(45, 50).low);
  CHECK(s["incumbent_evaluation"] == 2);
  CHECK(s["incumbent_update"][0].get<double>() == 0.1 + 0.2);
  CHECK(s["incumbent_update"][1].get<double>() == -1.0 / 3.0);
  CHECK(s["episodes_to_80"] == 30);
  CHECK(s["training_episodes"] == 60);
  CHECK(s["training_budget"] == 100);
  CHECK(s["progress"].get<double>() == 0.6);
  CHECK(s["trials"]["complete"] == 5);
  CHECK(s["trials"]["pending"] == 1);
  CHECK(s["wall_seconds"].get<double>() == 0.1 + 0.7);

  REQUIRE(a["trials"].size() == 6);
  const nlohmann::json& t3 = a["trials"][3];
  CHECK(t3["number"] == 3);
  CHECK(t3["update"][0].get<double>() == 0.1 * 3 + 0.2);
  CHECK(t3["update"][1].get<double>() == 1e-300);
  CHECK(t3["successes"] == 7);
  CHECK(t3["episodes"] == 10);
  CHECK(t3["status"] == "complete");
  CHECK(t3["cost"].get<double>() == 1.0 - 7 / 10.0);
  CHECK(a["trials"][5]["status"] == "pending");
  CHECK(a["trials"][5]["cost"].is_null());  // NaN until complete

  REQUIRE(a["evaluations"].size() == 3);
  const nlohmann::json& e1 = a["evaluations"][1];
  CHECK(e1["number"] == 1);
  CHECK(e1["trial"] == 2);
  CHECK(e1["training_episodes"] == 30);
  CHECK(e1["successes"] == 41);
  CHECK(e1["episodes"] == 50);
  CHECK(e1["status"] == "complete");
  REQUIRE(a["curve"].size() == 3);
  CHECK(a["curve"][1]["success"].get<double>() == 0.82);

  const nlohmann::json& b = doc["runs"][1];
  CHECK(b["summary"]["episodes_to_80"].is_null());
  CHECK(a["summary"]["sensed_episodes"] == 10);
  CHECK(b["summary"]["sensed_episodes"] == 0);
  CHECK(b["summary"]["status"] == "interrupted");
  CHECK(b["summary"]["incumbent_evaluation"] == 0);
  CHECK(b["summary"]["incumbent_success"].get<double>() == 0.5);
  CHECK(b["status_message"] == "stopped: \"disk, full\"\nretry");
  CHECK(b["evaluations"][1]["status"] == "pending");
  CHECK(b["curve"].size() == 1);
  CHECK(b["trials"][0]["status"] == "invalid");
  CHECK(b["trials"][0]["cost"].get<double>() == 1.0);

  // The listing has the same figures.
  const nlohmann::json listing = nlohmann::json::parse(
      RenderRunListingJson({MakeRunListing(reports[0]), MakeRunListing(reports[1])}));
  CHECK(listing["runs"][0]["incumbent_success"].get<double>() == 0.9);
  CHECK(listing["runs"][0]["progress"].get<double>() == 0.6);
  CHECK(listing["runs"][1]["trials"]["invalid"] == 1);
}

TEST_CASE("tables line their columns up", "[adapters][report][table]") {
  const std::vector<RunReport> reports = {ReachingRun(), StuckRun()};
  const std::string table = RenderReportTable(reports);
  INFO(table);
  CHECK(table.find("40.0 % [27.6, 53.8]") != std::string::npos);
  CHECK(table.find("90.0 % [78.6, 95.7]") != std::string::npos);
  CHECK(table.find("never") != std::string::npos);
  CHECK(table.find("60/100 (60 %)") != std::string::npos);
  CHECK(table.find("6 (1 pending)") != std::string::npos);
  // Header and rows have the STATUS column at the same offset.
  std::vector<std::string> lines;
  for (std::size_t start = 0; start < table.size();) {
    const std::size_t end = table.find('\n', start);
    lines.push_back(table.substr(start, end - start));
    start = end + 1;
  }
  REQUIRE(lines.size() >= 3);
  const std::size_t column = lines[0].find("STATUS");
  CHECK(lines[1].substr(column, 8) == "finished");
  CHECK(lines[2].substr(column, 11) == "interrupted");

  const std::string listing =
      RenderRunListingTable({MakeRunListing(reports[0]), MakeRunListing(reports[1])});
  INFO(listing);
  CHECK(listing.find("90.0 % (eval 2)") != std::string::npos);
  CHECK(listing.find("50.0 % (base)") != std::string::npos);
  CHECK(listing.find("1 (1 invalid)") != std::string::npos);
}

TEST_CASE("learning-curve axes end on a round number", "[adapters][report][svg]") {
  std::vector<RunReport> reports = {ReachingRun()};
  LearningCurveAxes axes = LearningCurveAxesFor(reports);
  CHECK(axes.x_max == 100.0);
  CHECK(axes.x_step == 10.0);
  reports[0].training_budget = 500;
  CHECK(LearningCurveAxesFor(reports).x_max == 500.0);
  reports[0].training_budget = 1234;
  axes = LearningCurveAxesFor(reports);
  CHECK(axes.x_step == 200.0);
  CHECK(axes.x_max == 1400.0);
  CHECK(LearningCurveAxesFor({}).x_max == 1.0);
  LearningCurvePlotOptions narrow;
  narrow.width = 200.0;  // leaves no room between the margins
  std::string why;
  CHECK_FALSE(narrow.IsValid(&why));
  CHECK(why.find("-70.0 x 390.0") != std::string::npos);
  CHECK_THROWS_AS(LearningCurveAxesFor(reports, narrow), InvalidArgument);
}

TEST_CASE("the learning-curve SVG is well-formed and puts points where they belong",
          "[adapters][report][svg]") {
  RunReport a = ReachingRun();
  // A known point: 50 % of the held-out episodes at 50 of 100 training episodes.
  a.curve[2].success = EstimateSuccess(25, 50);
  RunReport b = StuckRun();
  b.name = "door <b> & \"c\"";  // names are escaped wherever they appear
  const std::string svg = RenderLearningCurveSvg({a, b});
  INFO(svg);

  CHECK(svg.rfind("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg ", 0) == 0);
  std::multiset<std::string> elements;
  CHECK(XmlProblem(svg, &elements).empty());
  CHECK(XmlProblem("<svg><g></svg></g>", &elements) == "closing svg out of order");
  CHECK(XmlProblem("<svg><text>a & b</text></svg>", &elements).find("entity") !=
        std::string::npos);
  CHECK(elements.count("polyline") >= 3);  // the frame and one step line per evaluated run
  CHECK(elements.count("polygon") == 2);   // one band per evaluated run

  // Default geometry: the plot spans x 70–660 (590 px) and y 50–440 (390 px).
  CHECK(svg.find("<circle cx=\"365.00\" cy=\"245.00\"") != std::string::npos);
  // The base policy (40 %) of the first run: dashed across the full width.
  const LearningCurveAxes axes = LearningCurveAxesFor({a, b});
  const std::string base_y = TwoDecimals(axes.Y(0.4));
  CHECK(base_y == "284.00");
  CHECK(svg.find("<line class=\"base\" x1=\"70.00\" y1=\"284.00\" x2=\"660.00\" y2=\"284.00\" "
                 "stroke=\"#4e79a7\" stroke-width=\"1.5\" stroke-dasharray=\"6 4\"/>") !=
        std::string::npos);
  // The step line: base 40 % until 30 episodes, 82 % until 50, then 50 % to the 60 stored.
  CHECK(svg.find("<polyline class=\"incumbent\" points=\"70.00,284.00 247.00,284.00 "
                 "247.00,120.20 365.00,120.20 365.00,245.00 424.00,245.00\"") !=
        std::string::npos);
  CHECK(svg.find("door &lt;b&gt; &amp; &quot;c&quot;") != std::string::npos);
  CHECK(svg.find("door <b>") == std::string::npos);
  CHECK(svg.find("Deep-evaluated success vs. training episodes") != std::string::npos);
  CHECK(svg.find(">100</text>") != std::string::npos);   // the last x tick
  CHECK(svg.find(">100 %</text>") != std::string::npos);  // the top y tick
}

}  // namespace boptgmm
