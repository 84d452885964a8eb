// bopt-gmm runs / report: what the stored optimisation runs achieved, read
// from the SQLite trial store without ever writing to it.

#include <iostream>
#include <string>
#include <vector>

#include "boptgmm/adapters/report/report_formats.h"
#include "boptgmm/adapters/sqlite/sqlite_trial_store.h"
#include "boptgmm/application/report_runs.h"
#include "boptgmm/infrastructure/atomic_file.h"
#include "cli.h"
#include "commands.h"

namespace boptgmm::cli {
namespace {

enum class ReportFormat { kTable, kCsv, kJson };

ReportFormat ParseReportFormat(const std::string& text) {
  if (text == "table") return ReportFormat::kTable;
  if (text == "csv") return ReportFormat::kCsv;
  if (text == "json") return ReportFormat::kJson;
  throw UsageError("--format: '" + text + "' is not one of table, csv, json");
}

const CommandInfo kRunsInfo{
    .name = "runs",
    .synopsis = "[--db FILE] [--format table|csv|json] [options]",
    .summary =
        "Lists the optimisation runs stored in the database, one line per run: name, kind,\n"
        "task, status, training episodes against the budget, trials (invalid and pending\n"
        "ones counted in brackets) and the incumbent's deep-evaluated success. A run whose\n"
        "process died without stopping it shows as 'stopped unexpectedly' (resume it with\n"
        "'bopt-gmm resume'). The database is opened read-only.",
};

const CommandInfo kReportInfo{
    .name = "report",
    .synopsis = "[--db FILE] [--run NAME ...] [--format table|csv|json] [--plot FILE.svg] "
                "[options]",
    .summary =
        "Reports what stored runs achieved: base and incumbent success on the held-out\n"
        "deep-evaluation episodes with Wilson 95 % intervals, the training episodes until\n"
        "the deep-evaluated incumbent first reached 80 % (episodes_to_80), trials and wall\n"
        "time; every run by default, or those named by --run (repeatable). --format json\n"
        "adds every trial and deep evaluation with numbers in full precision, so that two\n"
        "runs can be compared exactly. --plot writes an SVG learning curve: deep-evaluated\n"
        "success against training episodes for each run, the base policy dashed. The\n"
        "database is opened read-only.",
};

void AddCommonOptions(po::options_description& options) {
  options.add_options()
      ("db", po::value<std::string>()->value_name("FILE")->default_value("runs.db"),
       "the run database (SQLite) written by 'bopt-gmm optimize'")
      ("format", po::value<std::string>()->value_name("FMT")->default_value("table"),
       "output: table, csv or json");
}

po::options_description RunsOptions() {
  po::options_description options("Options");
  AddCommonOptions(options);
  return options;
}

po::options_description ReportOptions() {
  po::options_description options("Options");
  AddCommonOptions(options);
  options.add_options()
      ("run", po::value<std::vector<std::string>>()->value_name("NAME")->composing(),
       "a run to report (repeat for several; default: every run)")
      ("plot", po::value<std::string>()->value_name("FILE"),
       "also write the learning curves as SVG to FILE");
  return options;
}

// Reports never write the database: a read-only connection cannot disturb a
// run that another process is writing right now.
std::unique_ptr<TrialStoreReader> OpenForReading(const std::string& path) {
  if (path.empty()) throw UsageError("--db: the path is empty");
  return OpenSqliteTrialStoreReader(path);
}

}  // namespace

int RunListRuns(int argc, char** argv) {
  return RunGuarded(kRunsInfo.name, [&] {
    const Invocation in = Parse(kRunsInfo, RunsOptions(), argc, argv);
    if (in.help_printed) return kExitSuccess;
    const ReportFormat format = ParseReportFormat(Get<std::string>(in, "format"));
    const std::string db = Get<std::string>(in, "db");

    const auto store = OpenForReading(db);
    const std::vector<RunListing> runs = ListRuns(*store);
    switch (format) {
      case ReportFormat::kTable:
        if (runs.empty()) {
          std::cout << "no runs in " << db << " (start one with 'bopt-gmm optimize --db " << db
                    << "')\n";
        } else {
          std::cout << RenderRunListingTable(runs);
        }
        break;
      case ReportFormat::kCsv: std::cout << RenderRunListingCsv(runs); break;
      case ReportFormat::kJson: std::cout << RenderRunListingJson(runs); break;
    }
    return kExitSuccess;
  });
}

int RunReportRuns(int argc, char** argv) {
  return RunGuarded(kReportInfo.name, [&] {
    const Invocation in = Parse(kReportInfo, ReportOptions(), argc, argv);
    if (in.help_printed) return kExitSuccess;
    const ReportFormat format = ParseReportFormat(Get<std::string>(in, "format"));
    const std::string db = Get<std::string>(in, "db");
    std::vector<std::string> names;
    if (in.values.count("run")) names = Get<std::vector<std::string>>(in, "run");
    Logger log(std::cerr, in.log_level);

    // The plot must not land on the database it is drawn from (or any other).
    if (in.values.count("plot")) {
      CheckOutputTarget("--plot", Get<std::string>(in, "plot"), {{"--db", db}});
    }
    const auto store = OpenForReading(db);
    const std::vector<boptgmm::RunReport> reports = ReportRuns(*store, names);
    if (in.values.count("plot")) {
      const std::string plot = Get<std::string>(in, "plot");
      WriteFileAtomically(plot, RenderLearningCurveSvg(reports));
      log.Info("wrote the learning curves of " + std::to_string(reports.size()) +
               " run(s) to " + plot);
    }
    switch (format) {
      case ReportFormat::kTable:
        if (reports.empty()) {
          std::cout << "no runs in " << db << " (start one with 'bopt-gmm optimize --db " << db
                    << "')\n";
        } else {
          std::cout << RenderReportTable(reports);
        }
        break;
      case ReportFormat::kCsv: std::cout << RenderReportCsv(reports); break;
      case ReportFormat::kJson: std::cout << RenderReportJson(reports); break;
    }
    return kExitSuccess;
  });
}

}  // namespace boptgmm::cli
