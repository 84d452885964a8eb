#include <cstring>
#include <iostream>
#include <string>

#include "bench_commands.h"

namespace {

struct Command {
  const char* name;
  int (*run)(int, char**);
  const char* summary;
};

constexpr Command kCommands[] = {
    {"gmr", boptgmm::bench::RunGmr, "GMR evaluation time per query"},
    {"em", boptgmm::bench::RunEm, "EM fit time and log-likelihood"},
    {"optimizer", boptgmm::bench::RunOptimizer, "BO traces on test functions (CSV)"},
    {"surrogate", boptgmm::bench::RunSurrogate, "random-forest fit/predict, EI and Sobol cost"},
    {"simulation", boptgmm::bench::RunSimulation, "MuJoCo physics/control/episode throughput"},
    {"calibrate", boptgmm::bench::RunCalibrate, "task calibration: base GMM and update search"},
    {"trial-store", boptgmm::bench::RunTrialStore, "SQLite AddEpisode time, synchronous FULL/NORMAL"},
    {"dds", boptgmm::bench::RunDds, "control loop over DDS: state-to-command latency, jitter"},
    {"tags", boptgmm::bench::RunTags, "AprilTag detection + pose: time per frame, frames/s, accuracy"},
    {"render", boptgmm::bench::RunRender, "MuJoCo scene camera (EGL): time per rendered frame"},
};

void PrintUsage(std::ostream& out) {
  out << "usage: bopt-gmm-bench <command> [options]\n\ncommands:\n";
  for (const Command& c : kCommands) out << "  " << c.name << "\t" << c.summary << "\n";
  out << "\n'bopt-gmm-bench <command> --help' lists a command's options.\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    PrintUsage(argc < 2 ? std::cerr : std::cout);
    return argc < 2 ? 2 : 0;
  }
  for (const Command& c : kCommands) {
    if (std::strcmp(argv[1], c.name) == 0) return c.run(argc - 1, argv + 1);
  }
  std::cerr << "bopt-gmm-bench: unknown command '" << argv[1] << "'\n";
  PrintUsage(std::cerr);
  return 2;
}
