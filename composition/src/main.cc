// bopt-gmm: learn robot skills as GMMs and improve them by Bayesian
// optimisation. This file only dispatches to the sub-commands.

#include <cstring>
#include <iostream>

#include "cli.h"
#include "commands.h"
#include "optimize_commands.h"
#include "sensing_commands.h"
#include "simulation_commands.h"

namespace {

struct Command {
  const char* name;
  int (*run)(int, char**);
  const char* summary;
};

constexpr Command kCommands[] = {
    {"optimize", boptgmm::cli::RunOptimize,
     "improve a policy on a simulated task by Bayesian optimisation (start here)"},
    {"resume", boptgmm::cli::RunResume, "continue a stored run exactly where it stopped"},
    {"runs", boptgmm::cli::RunListRuns, "list the stored runs with status and progress"},
    {"report", boptgmm::cli::RunReportRuns,
     "base vs. incumbent success, episodes to 80 %, learning curves (table/CSV/JSON/SVG)"},
    {"export", boptgmm::cli::RunExport, "write a stored run's incumbent policy as policy JSON"},
    {"evaluate", boptgmm::cli::RunEvaluate, "success rate of a policy on a simulated task"},
    {"demos", boptgmm::cli::RunDemos, "record scripted demonstrations of a simulated task (CSV)"},
    {"sense", boptgmm::cli::RunSense,
     "what the AprilTag success sensor sees, frame by frame (setting up a camera)"},
    {"calibrate-camera", boptgmm::cli::RunCalibrateCamera,
     "camera intrinsics from chessboard images, as OpenCV's calibration YAML"},
    {"graph", boptgmm::cli::RunGraph, "print the optimize command's component graph (DOT)"},
    {"quickstart", boptgmm::cli::RunQuickstart,
     "synthetic demos, fit a policy, roll it out (no simulator; a second)"},
    {"fit", boptgmm::cli::RunFit, "fit a GMM policy to demonstrations (CSV) by EM"},
    {"predict", boptgmm::cli::RunPredict, "evaluate a policy's velocities at points (CSV)"},
    {"inspect", boptgmm::cli::RunInspect, "show a policy's weights, means and stability"},
};

void PrintUsage(std::ostream& out) {
  out << "usage: bopt-gmm <command> [options]\n\n"
         "Learns robot skills as Gaussian mixture models over [s, ds/dt] (fit by EM,\n"
         "executed by Gaussian mixture regression).\n\ncommands:\n";
  for (const Command& c : kCommands) {
    out << "  " << c.name << std::string(18 - std::strlen(c.name), ' ') << c.summary << "\n";
  }
  out << "\n'bopt-gmm <command> --help' lists a command's options; "
         "'bopt-gmm --version' prints the version.\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    PrintUsage(std::cerr);
    return boptgmm::cli::kExitUsage;
  }
  const char* name = argv[1];
  if (std::strcmp(name, "--help") == 0 || std::strcmp(name, "-h") == 0 ||
      std::strcmp(name, "help") == 0) {
    PrintUsage(std::cout);
    return boptgmm::cli::kExitSuccess;
  }
  if (std::strcmp(name, "--version") == 0) {
    std::cout << "bopt-gmm " << boptgmm::cli::SoftwareVersion() << "\n";
    return boptgmm::cli::kExitSuccess;
  }
  for (const Command& c : kCommands) {
    if (std::strcmp(name, c.name) == 0) return c.run(argc - 1, argv + 1);
  }
  std::cerr << "bopt-gmm: error: unknown command '" << name
            << "' (see 'bopt-gmm --help')\n";
  return boptgmm::cli::kExitUsage;
}
