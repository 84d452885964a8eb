#pragma once
// The sub-commands of bopt-gmm. Each receives argv with argv[0] = its name
// and returns the process exit code (cli.h: 0 success, 1 failure, 2 usage).

namespace boptgmm::cli {

int RunFit(int argc, char** argv);
int RunPredict(int argc, char** argv);
int RunInspect(int argc, char** argv);
int RunQuickstart(int argc, char** argv);
/// `runs [--db FILE] [--format table|csv|json]`: one line per stored run.
int RunListRuns(int argc, char** argv);
/// `report [--db FILE] [--run NAME ...] [--format ...] [--plot FILE]`.
int RunReportRuns(int argc, char** argv);

}  // namespace boptgmm::cli
