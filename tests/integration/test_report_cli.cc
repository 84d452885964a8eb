// Runs the real `bopt-gmm runs` and `bopt-gmm report` on a database written
// through the SQLite adapter: listings, exact JSON numbers, CSV rows, the SVG
// plot, one-line errors for unknown runs and missing databases, and that
// reading never changes the file.

#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "adapters/temp_dir.h"
#include "application/fake_trial_store.h"
#include "boptgmm/adapters/sqlite/sqlite_trial_store.h"
#include "boptgmm/application/episodes.h"
#include "boptgmm/application/ports/trial_store.h"
#include "integration/run_cli.h"

namespace boptgmm {
namespace {

using testing::CheckFails;
using testing::CountLines;
using testing::ReadText;
using testing::TempDir;
using testing::WriteText;
using Outcome = testing::CliOutcome;

Outcome Run(const TempDir& dir, const std::string& args) { return testing::RunCli(dir, args); }

Gmm UnitGmm() {
  return Gmm(Eigen::VectorXd::Ones(1), {Eigen::VectorXd::Zero(6)},
             {Eigen::MatrixXd::Identity(6, 6)}, 3);
}

RunDefinition Definition(const std::string& name, const std::string& task) {
  RunDefinition run;
  run.name = name;
  run.seed = 11;
  run.kind = "bopt";
  run.configuration = {{"task", task},          {"update", "weights+eig"},
                       {"episodes", "40"},      {"eval_episodes", "10"},
                       {"deep_eval_episodes", "20"}, {"seed", "11"}};
  run.base_policy = UnitGmm();
  run.software_version = "0.1.0";
  run.created_utc = "2026-12-14T07:00:00Z";
  return run;
}

// A trial of 10 episodes, `successes` of them successful, stored as the optimiser stores it.
void StoreTrial(TrialStore& store, const std::string& run, int number,
                const Eigen::VectorXd& update, int successes) {
  TrialRecord trial;
  trial.number = number;
  trial.update = update;
  trial.episodes = 10;
  store.AddTrial(run, trial);
  for (int i = 0; i < 10; ++i) {
    EpisodeRecord episode;
    episode.set = EpisodeSet::kTraining;
    episode.owner = number;
    episode.index = i;
    episode.seed = 1000u * static_cast<unsigned>(number) + static_cast<unsigned>(i);
    episode.reason = i < successes ? EpisodeStatus::kSuccess : EpisodeStatus::kHorizon;
    episode.steps = 100 + i;
    store.AddEpisode(run, episode);
  }
  store.CompleteTrial(run, number, successes, 1.0 - successes / 10.0);
}

void StoreEvaluation(TrialStore& store, const std::string& run, int number, int trial,
                     int training_episodes, int successes, const Eigen::VectorXd& update) {
  EvaluationRecord evaluation;
  evaluation.number = number;
  evaluation.trial = trial;
  evaluation.update = update;
  evaluation.training_episodes = training_episodes;
  evaluation.episodes = 20;
  store.AddEvaluation(run, evaluation);
  store.CompleteEvaluation(run, number, successes);
}

// drawer-a: base 8/20, incumbent 17/20 (85 %) after trial 1 at 20 episodes,
// finished after 40 episodes. door-b: base 10/20, one trial, its process died.
void WriteDatabase(const std::filesystem::path& path) {
  const testing::FakeClock clock;
  const auto store = OpenSqliteTrialStore({.path = path, .clock = &clock});
  store->CreateRun(Definition("drawer-a", "drawer"));
  StoreEvaluation(*store, "drawer-a", 0, -1, 0, 8, Eigen::VectorXd());
  const Eigen::Vector2d first(0.1 + 0.2, -1.0 / 3.0);
  const Eigen::Vector2d second(0.7, 1e-300);
  StoreTrial(*store, "drawer-a", 0, first, 3);
  StoreTrial(*store, "drawer-a", 1, second, 9);
  StoreEvaluation(*store, "drawer-a", 1, 1, 20, 17, second);
  StoreTrial(*store, "drawer-a", 2, first, 5);
  StoreTrial(*store, "drawer-a", 3, second, 8);
  store->SetRunStatus("drawer-a", RunStatus::kFinished, 42.5, "");

  store->CreateRun(Definition("door-b", "door"));
  StoreEvaluation(*store, "door-b", 0, -1, 0, 10, Eigen::VectorXd());
  StoreTrial(*store, "door-b", 0, first, 2);
}

}  // namespace

TEST_CASE("runs and report read a database written by the SQLite store",
          "[integration][report]") {
  TempDir dir;
  WriteDatabase(dir / "runs.db");
  const std::string before = ReadText(dir / "runs.db");

  SECTION("runs lists one line per run") {
    const Outcome runs = Run(dir, "runs --db runs.db");
    INFO("stdout: " << runs.out << "\nstderr: " << runs.err);
    REQUIRE(runs.exit_code == 0);
    CHECK(runs.err.empty());
    CHECK(CountLines(runs.out) == 3);  // header + 2 runs
    const std::size_t a = runs.out.find("drawer-a");
    const std::size_t b = runs.out.find("door-b");
    REQUIRE(a != std::string::npos);
    REQUIRE(b != std::string::npos);
    CHECK(a < b);  // creation order
    CHECK(runs.out.find("finished") != std::string::npos);
    CHECK(runs.out.find("stopped unexpectedly") != std::string::npos);
    CHECK(runs.out.find("40/40 (100 %)") != std::string::npos);
    CHECK(runs.out.find("85.0 % (eval 1)") != std::string::npos);
    CHECK(runs.out.find("50.0 % (base)") != std::string::npos);

    const Outcome json = Run(dir, "runs --db runs.db --format json");
    REQUIRE(json.exit_code == 0);
    const nlohmann::json listing = nlohmann::json::parse(json.out);
    REQUIRE(listing["runs"].size() == 2);
    CHECK(listing["runs"][0]["training_episodes"] == 40);
    CHECK(listing["runs"][0]["progress"].get<double>() == 1.0);
    CHECK(listing["runs"][1]["progress"].get<double>() == 0.25);
    CHECK(listing["runs"][1]["status"] == "stopped unexpectedly");

    const Outcome csv = Run(dir, "runs --db runs.db --format csv");
    REQUIRE(csv.exit_code == 0);
    CHECK(CountLines(csv.out) == 3);
    CHECK(csv.out.rfind("name,kind,task,status,", 0) == 0);
  }

  SECTION("report --format json gives the exact numbers") {
    const Outcome report = Run(dir, "report --db runs.db --format json");
    INFO("stderr: " << report.err);
    REQUIRE(report.exit_code == 0);
    const nlohmann::json doc = nlohmann::json::parse(report.out);
    REQUIRE(doc["runs"].size() == 2);
    const nlohmann::json& a = doc["runs"][0];
    CHECK(a["name"] == "drawer-a");
    const nlohmann::json& s = a["summary"];
    CHECK(s["status"] == "finished");
    CHECK(s["base_success"].get<double>() == 0.4);
    CHECK(s["base_interval"]["low"].get<double>() == WilsonInterval(8, 20).low);
    CHECK(s["base_interval"]["high"].get<double>() == WilsonInterval(8, 20).high);
    CHECK(s["incumbent_success"].get<double>() == 0.85);
    CHECK(s["incumbent_interval"]["low"].get<double>() == WilsonInterval(17, 20).low);
    CHECK(s["incumbent_evaluation"] == 1);
    CHECK(s["incumbent_update"][1].get<double>() == 1e-300);
    CHECK(s["episodes_to_80"] == 20);
    CHECK(s["training_episodes"] == 40);
    CHECK(s["trials"]["complete"] == 4);
    CHECK(s["wall_seconds"].get<double>() == 42.5);
    REQUIRE(a["trials"].size() == 4);
    CHECK(a["trials"][0]["update"][0].get<double>() == 0.1 + 0.2);
    CHECK(a["trials"][0]["update"][1].get<double>() == -1.0 / 3.0);
    CHECK(a["trials"][0]["successes"] == 3);
    CHECK(a["trials"][0]["cost"].get<double>() == 1.0 - 3 / 10.0);
    CHECK(a["trials"][2]["status"] == "complete");
    REQUIRE(a["evaluations"].size() == 2);
    CHECK(a["evaluations"][1]["trial"] == 1);
    CHECK(a["evaluations"][1]["training_episodes"] == 20);
    CHECK(a["evaluations"][1]["successes"] == 17);

    const nlohmann::json& b = doc["runs"][1];
    CHECK(b["summary"]["episodes_to_80"].is_null());
    CHECK(b["summary"]["incumbent_evaluation"] == 0);
    CHECK(b["summary"]["status"] == "stopped unexpectedly");

    // --run chooses and orders.
    const Outcome one = Run(dir, "report --db runs.db --run door-b --run drawer-a --format csv");
    REQUIRE(one.exit_code == 0);
    CHECK(CountLines(one.out) == 3);
    CHECK(one.out.find("\ndoor-b,") < one.out.find("\ndrawer-a,"));
  }

  SECTION("report --plot writes an SVG and the table still goes to stdout") {
    const Outcome report = Run(dir, "report --db runs.db --plot curve.svg");
    INFO("stderr: " << report.err);
    REQUIRE(report.exit_code == 0);
    CHECK(report.out.find("40.0 % [") != std::string::npos);
    const std::string svg = ReadText(dir / "curve.svg");
    CHECK(svg.rfind("<?xml", 0) == 0);
    CHECK(svg.find("<svg xmlns=\"http://www.w3.org/2000/svg\"") != std::string::npos);
    CHECK(svg.find(">drawer-a</text>") != std::string::npos);
    CHECK(svg.find(">door-b</text>") != std::string::npos);
    CHECK(svg.substr(svg.size() - 7) == "</svg>\n");
  }

  SECTION("an unknown run is one line naming it and the known runs") {
    const Outcome report = Run(dir, "report --db runs.db --run drawer-a --run nope");
    CheckFails(report, 1, "report", "no run named 'nope'");
    CHECK(report.err.find("known runs: drawer-a, door-b") != std::string::npos);
    CHECK(report.out.empty());
  }

  SECTION("a bad format is a usage error") {
    CheckFails(Run(dir, "report --db runs.db --format xml"), 2, "report",
               "'xml' is not one of table, csv, json");
    CheckFails(Run(dir, "runs --db runs.db --format text"), 2, "runs", "--format");
  }

  // Whatever was asked, the database is as written.
  CHECK(ReadText(dir / "runs.db") == before);
}

TEST_CASE("a run whose lock a live process holds is listed as running",
          "[integration][report]") {
  TempDir dir;
  WriteDatabase(dir / "runs.db");
  const testing::FakeClock clock;
  const auto writer = OpenSqliteTrialStore({.path = dir / "runs.db", .clock = &clock});
  const auto lock = writer->LockRun("door-b");
  const Outcome runs = Run(dir, "runs --db runs.db --format json");
  INFO("stderr: " << runs.err);
  REQUIRE(runs.exit_code == 0);
  const nlohmann::json listing = nlohmann::json::parse(runs.out);
  CHECK(listing["runs"][0]["status"] == "finished");
  CHECK(listing["runs"][1]["status"] == "running");
}

TEST_CASE("runs and report refuse a missing database without creating it",
          "[integration][report]") {
  TempDir dir;
  CheckFails(Run(dir, "runs --db missing.db"), 1, "runs", "missing.db");
  CheckFails(Run(dir, "report --db missing.db"), 1, "report", "missing.db");
  CHECK_FALSE(std::filesystem::exists(dir / "missing.db"));
  CHECK(dir.Entries().empty());
}

TEST_CASE("report --plot and export --out refuse to overwrite the database",
          "[integration][report]") {
  TempDir dir;
  WriteDatabase(dir / "runs.db");
  const std::string before = ReadText(dir / "runs.db");
  std::filesystem::create_symlink("runs.db", dir / "alias.db");
  std::filesystem::create_directory(dir / "plots");
  WriteDatabase(dir / "other.db");
  const std::string other = ReadText(dir / "other.db");
  const std::vector<std::string> entries = dir.Entries();

  // The same file by any name: itself, another spelling, a symlink.
  for (const char* target : {"runs.db", "./runs.db", "plots/../runs.db", "alias.db"}) {
    INFO(target);
    const std::string t = target;
    CheckFails(Run(dir, "report --db runs.db --plot " + t), 1, "report",
               t + ": cannot be the --plot output: it is the file read by --db (runs.db); "
                   "choose another file");
    CheckFails(Run(dir, "export --db runs.db --run drawer-a --out " + t), 1, "export",
               t + ": cannot be the --out output: it is the file read by --db (runs.db)");
  }
  // Another database, and a directory.
  CheckFails(Run(dir, "report --db runs.db --plot other.db"), 1, "report",
             "other.db: cannot be the --plot output: it is an SQLite database");
  CheckFails(Run(dir, "export --db runs.db --run drawer-a --out other.db"), 1, "export",
             "other.db: cannot be the --out output: it is an SQLite database");
  CheckFails(Run(dir, "report --db runs.db --plot plots"), 1, "report",
             "plots: cannot be the --plot output: it is a directory");

  CHECK(ReadText(dir / "runs.db") == before);
  CHECK(ReadText(dir / "other.db") == other);
  CHECK(std::filesystem::is_symlink(dir / "alias.db"));
  CHECK(std::filesystem::is_empty(dir / "plots"));
  CHECK(dir.Entries() == entries);

  // A plain file is still replaced, through the one atomic writer.
  const Outcome plot = Run(dir, "report --db runs.db --plot plots/curve.svg");
  INFO(plot.err);
  REQUIRE(plot.exit_code == 0);
  CHECK(ReadText(dir / "plots" / "curve.svg").rfind("<?xml", 0) == 0);
  CHECK(testing::TemporaryFiles(dir.path()).empty());
}

TEST_CASE("resume and the readers leave an empty or cut-short database as it is",
          "[integration][report]") {
  TempDir dir;
  WriteText(dir / "empty.db", "");
  // resume never creates: an empty file is no database to resume.
  CheckFails(Run(dir, "resume --db empty.db --run door-b"), 1, "resume", "empty (0 bytes)");
  CheckFails(Run(dir, "runs --db empty.db"), 1, "runs", "empty.db");
  CHECK(std::filesystem::file_size(dir / "empty.db") == 0);
  WriteDatabase(dir / "runs.db");
  const std::string whole = ReadText(dir / "runs.db");
  const std::string cut = whole.substr(0, whole.size() - 3);
  WriteText(dir / "runs.db", cut);
  CheckFails(Run(dir, "runs --db runs.db"), 1, "runs", "not a whole number of its");
  CheckFails(Run(dir, "resume --db runs.db --run door-b"), 1, "resume", "cut short");
  CHECK(ReadText(dir / "runs.db") == cut);
  CHECK(dir.Entries() == std::vector<std::string>{"empty.db", "runs.db"});
}

}  // namespace boptgmm
