// `bopt-gmm-bench trial-store`: what durability costs — the time of one
// AddEpisode (one committed transaction) in the SQLite trial store with
// synchronous=FULL and =NORMAL, with and without a stored trajectory.

#include <stdlib.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "bench_commands.h"
#include "boptgmm/adapters/sqlite/sqlite_trial_store.h"
#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/gmm.h"
#include "boptgmm/infrastructure/clocks.h"

namespace boptgmm::bench {
namespace {

namespace fs = std::filesystem;
using Stopwatch = std::chrono::steady_clock;

struct Arguments {
  int episodes = 300;
  int rows = 200;  // control periods kept per trajectory (N x 3 positions)
  fs::path dir = ".";
};

void PrintHelp() {
  std::cout << "usage: bopt-gmm-bench trial-store [--episodes N] [--rows R] [--dir DIR]\n\n"
               "Times AddEpisode (one committed SQLite transaction each) in a fresh database\n"
               "under DIR (default: the current directory; use the disk the runs will live on,\n"
               "not a tmpfs) for synchronous=FULL and NORMAL, without positions and with an\n"
               "R x 3 trajectory (default 200). The database is removed afterwards.\n";
}

Gmm SmallPolicy() {
  Eigen::VectorXd weights(1);
  weights << 1.0;
  return Gmm(weights, {Eigen::VectorXd::Zero(6)}, {Eigen::MatrixXd::Identity(6, 6)}, 3);
}

struct Figures {
  double median_ms;
  double p95_ms;
  double mean_ms;
};

Figures Time(const fs::path& path, SqliteTrialStoreOptions::Synchronous synchronous,
             const Arguments& args, bool with_positions) {
  std::error_code ignored;
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(path.string() + suffix, ignored);
  const SystemClock clock;
  const auto store =
      OpenSqliteTrialStore({.path = path, .synchronous = synchronous, .clock = &clock});
  store->CreateRun(RunDefinition{.name = "bench",
                                 .seed = 1,
                                 .kind = "bopt",
                                 .configuration = {{"bench", "trial-store"}},
                                 .base_policy = SmallPolicy(),
                                 .software_version = "bench",
                                 .created_utc = "2026-12-14T00:00:00Z"});
  store->AddTrial("bench", TrialRecord{.number = 0,
                                       .update = Eigen::VectorXd::Constant(4, 0.25),
                                       .status = TrialStatus::kPending,
                                       .episodes = args.episodes,
                                       .successes = 0,
                                       .cost = std::numeric_limits<double>::quiet_NaN(),
                                       .message = ""});
  const Eigen::MatrixXd positions =
      with_positions ? Eigen::MatrixXd::Constant(args.rows, 3, 0.125) : Eigen::MatrixXd();
  std::vector<double> ms;
  ms.reserve(static_cast<std::size_t>(args.episodes));
  for (int i = 0; i < args.episodes; ++i) {
    const EpisodeRecord episode{.set = EpisodeSet::kTraining,
                                .owner = 0,
                                .index = i,
                                .seed = 1000u + static_cast<std::uint64_t>(i),
                                .reason = EpisodeStatus::kSuccess,
                                .steps = 200,
                                .final_progress = 0.5,
                                .duration_seconds = 10.0,
                                .message = "",
                                .positions = positions};
    const auto start = Stopwatch::now();
    store->AddEpisode("bench", episode);
    ms.push_back(std::chrono::duration<double, std::milli>(Stopwatch::now() - start).count());
  }
  std::sort(ms.begin(), ms.end());
  double sum = 0.0;
  for (const double t : ms) sum += t;
  return Figures{ms[ms.size() / 2], ms[std::min(ms.size() - 1, ms.size() * 95 / 100)],
                 sum / static_cast<double>(ms.size())};
}

}  // namespace

int RunTrialStore(int argc, char** argv) {
  Arguments args;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--help" || flag == "-h") {
      PrintHelp();
      return 0;
    }
    if (i + 1 >= argc) {
      std::cerr << "trial-store: " << flag << " needs a value\n";
      return 2;
    }
    const std::string value = argv[++i];
    if (flag == "--episodes") {
      args.episodes = std::max(1, std::atoi(value.c_str()));
    } else if (flag == "--rows") {
      args.rows = std::max(1, std::atoi(value.c_str()));
    } else if (flag == "--dir") {
      args.dir = value;
    } else {
      std::cerr << "trial-store: unknown option " << flag << "\n";
      return 2;
    }
  }
  std::string pattern = (args.dir / "bopt-gmm-bench-store-XXXXXX").string();
  if (::mkdtemp(pattern.data()) == nullptr) {
    std::cerr << "trial-store: cannot create a directory under " << args.dir << ": "
              << std::strerror(errno) << "\n";
    return 1;
  }
  const fs::path work = pattern;
  int code = 0;
  try {
    std::cout << "AddEpisode, " << args.episodes << " episodes each, in " << work.string() << "\n"
              << std::left << std::setw(12) << "synchronous" << std::setw(18) << "positions"
              << std::right << std::setw(12) << "median ms" << std::setw(12) << "p95 ms"
              << std::setw(12) << "mean ms" << "\n";
    using Sync = SqliteTrialStoreOptions::Synchronous;
    for (const Sync sync : {Sync::kFull, Sync::kNormal}) {
      for (const bool with_positions : {false, true}) {
        const Figures f = Time(work / "bench.db", sync, args, with_positions);
        std::cout << std::left << std::setw(12) << (sync == Sync::kFull ? "FULL" : "NORMAL")
                  << std::setw(18)
                  << (with_positions ? std::to_string(args.rows) + " x 3" : std::string("none"))
                  << std::right << std::fixed << std::setprecision(3) << std::setw(12)
                  << f.median_ms << std::setw(12) << f.p95_ms << std::setw(12) << f.mean_ms
                  << "\n";
      }
    }
  } catch (const Error& e) {
    std::cerr << "trial-store: " << e.what() << "\n";
    code = 1;
  }
  std::error_code ignored;
  fs::remove_all(work, ignored);
  return code;
}

}  // namespace boptgmm::bench
