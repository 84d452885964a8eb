// `bopt-gmm-bench em`: EM fit time and result quality on a fixed synthetic
// demonstration set (10 converging 3-D demos × 200 samples at 30 Hz → 2000×6 rows).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "bench_args.h"
#include "bench_commands.h"
#include "boptgmm/domain/demonstration.h"
#include "boptgmm/domain/em.h"
#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/random.h"
#include "boptgmm/infrastructure/atomic_file.h"

namespace boptgmm::bench {
namespace {

constexpr std::uint64_t kDataSeed = 20240607;
constexpr std::uint64_t kFitSeed = 7;
constexpr int kDemos = 10;
constexpr int kSamplesPerDemo = 200;
constexpr double kRateHz = 30.0;

// Ten demonstrations that spiral into an attractor at the origin of the
// object frame: each starts in a box 0.15–0.3 m away, decays exponentially
// with a rotating, decaying lateral swing, plus 0.5 mm position noise.
// Velocities are central differences, so every sample yields a row.
Eigen::MatrixXd SyntheticRows() {
  RandomEngine rng(kDataSeed);
  std::vector<Demonstration> demos;
  for (int demo = 0; demo < kDemos; ++demo) {
    Eigen::Vector3d start(0.15 + 0.15 * UniformUnit(rng), -0.1 + 0.2 * UniformUnit(rng),
                          0.1 + 0.1 * UniformUnit(rng));
    const double rate = 0.6 + 0.3 * UniformUnit(rng);      // 1/s
    const double swing = 0.03 + 0.03 * UniformUnit(rng);   // m
    const double turn = 1.0 + 1.0 * UniformUnit(rng);      // rad/s
    Demonstration d;
    d.times.resize(kSamplesPerDemo);
    d.positions.resize(kSamplesPerDemo, 3);
    for (int t = 0; t < kSamplesPerDemo; ++t) {
      const double time = t / kRateHz;
      const double decay = std::exp(-rate * time);
      const Eigen::Vector3d lateral(-std::sin(turn * time), std::cos(turn * time) - 1.0,
                                    0.5 * std::sin(2.0 * turn * time));
      Eigen::Vector3d p = decay * (start + swing * lateral);
      for (int i = 0; i < 3; ++i) p(i) += 0.0005 * StandardNormal(rng);
      d.times(t) = time;
      d.positions.row(t) = p.transpose();
    }
    demos.push_back(std::move(d));
  }
  return BuildTrainingRows(demos, {.velocity_estimate = VelocityEstimate::kCentralDifference});
}

struct Arguments {
  int repeats = 10;
  std::vector<int> components{3, 5, 7};
  std::vector<int> n_inits{1, 20};
  bool standardise_init = false;
  EmAcceleration acceleration = EmOptions{}.acceleration;
  EmKernels kernels = EmKernels::kAuto;
  bool exhaustive = EmOptions{}.restart_selection == RestartSelection::kExhaustive;
  int race_iterations = EmOptions{}.race_iterations;
  int race_survivors = EmOptions{}.race_survivors;
  int seeds = 0;
  std::string data_file;
};

void PrintHelp() {
  std::cout << "usage: bopt-gmm-bench em [--repeats N] [--components K] [--n-init N]\n"
               "                          [--standardise-init] [--write-data FILE]\n"
               "                          [--exhaustive | --race] [--race-iterations N]\n"
               "                          [--race-survivors N] [--seeds N]\n"
               "                          [--plain | --squarem]\n"
               "                          [--kernels auto|baseline|avx2]\n\n"
               "Fits a full-covariance GMM by EM to a fixed synthetic set of 10 converging\n"
               "3-D demonstrations x 200 samples (2000 x 6 rows [s, s_dot]) and prints the\n"
               "median and minimum time per fit, the mean log-likelihood and iterations.\n"
               "Defaults: K in {3, 5, 7}, n_init in {1, 20}, 10 repeats, reg_covar 1e-6,\n"
               "tol 1e-3, max_iter 100, k-means on raw coordinates (--standardise-init:\n"
               "on standardised ones). --write-data writes the rows as CSV (no header).\n"
               "Restarts follow EmOptions' default selection unless --race / --exhaustive\n"
               "(race burn-in and survivors: EmOptions defaults unless given). --seeds N\n"
               "instead fits once per engine seed 0..N-1 and prints the median, mean and\n"
               "minimum of the final mean log-likelihood (no timing). --plain / --squarem:\n"
               "EM acceleration (default: EmOptions', plain). --kernels: which compilation of the inner loops runs\n"
               "(same results). ext/rej: SQUAREM extrapolations kept/rejected by the\n"
               "winner; starts: distinct k-means starts among the restarts.\n";
}

// Returns 0 to run, or an exit code (help printed, or a usage error).
int Parse(int argc, char** argv, Arguments* args) {
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--help" || flag == "-h") {
      PrintHelp();
      return -1;
    }
    if (flag == "--standardise-init") {
      args->standardise_init = true;
      continue;
    }
    if (flag == "--plain" || flag == "--squarem") {
      args->acceleration = flag == "--plain" ? EmAcceleration::kNone : EmAcceleration::kSquarem;
      continue;
    }
    if (flag == "--exhaustive" || flag == "--race") {
      args->exhaustive = flag == "--exhaustive";
      continue;
    }
    if (i + 1 >= argc) {
      std::cerr << "bopt-gmm-bench em: " << flag << " needs a value\n";
      return 2;
    }
    const char* value = argv[++i];
    int number = 0;
    if (flag == "--write-data") {
      args->data_file = value;
    } else if (flag == "--kernels" && (std::strcmp(value, "auto") == 0 ||
                                       std::strcmp(value, "baseline") == 0 ||
                                       std::strcmp(value, "avx2") == 0)) {
      args->kernels = std::strcmp(value, "auto") == 0       ? EmKernels::kAuto
                      : std::strcmp(value, "baseline") == 0 ? EmKernels::kBaseline
                                                            : EmKernels::kAvx2;
    } else if (flag == "--repeats" && ParseInt(value, 1, 1000000, &number)) {
      args->repeats = number;
    } else if (flag == "--components" && ParseInt(value, 1, 1000000, &number)) {
      args->components = {number};
    } else if (flag == "--n-init" && ParseInt(value, 1, 1000000, &number)) {
      args->n_inits = {number};
    } else if (flag == "--race-iterations" && ParseInt(value, 1, 1000000, &number)) {
      args->race_iterations = number;
    } else if (flag == "--race-survivors" && ParseInt(value, 1, 1000000, &number)) {
      args->race_survivors = number;
    } else if (flag == "--seeds" && ParseInt(value, 1, 1000000, &number)) {
      args->seeds = number;
    } else {
      std::cerr << "bopt-gmm-bench em: bad option or value: " << flag << " " << value << "\n";
      return 2;
    }
  }
  return 0;
}

// Replaces the file through the project's one atomic writer.
void WriteCsv(const Eigen::MatrixXd& rows, const std::string& path) {
  std::ostringstream out;
  out << std::setprecision(17);
  for (Eigen::Index r = 0; r < rows.rows(); ++r) {
    for (Eigen::Index c = 0; c < rows.cols(); ++c) out << (c ? "," : "") << rows(r, c);
    out << "\n";
  }
  WriteFileAtomically(path, out.str());
}

}  // namespace

int RunEm(int argc, char** argv) {
  Arguments args;
  if (const int code = Parse(argc, argv, &args); code != 0) return code < 0 ? 0 : code;

  const Eigen::MatrixXd rows = SyntheticRows();
  if (!args.data_file.empty()) {
    try {
      WriteCsv(rows, args.data_file);
    } catch (const FileWriteError& e) {
      std::cerr << "bopt-gmm-bench em: " << e.what() << "\n";
      return 1;
    }
    std::cout << "wrote " << rows.rows() << " x " << rows.cols() << " rows to "
              << args.data_file << "\n";
  }

  std::cout << "EM on " << rows.rows() << " x " << rows.cols() << " rows, " << args.repeats
            << " repeats per setting (same seed each repeat)\n";
  std::cout << std::left << std::setw(4) << "K" << std::setw(8) << "n_init" << std::setw(13)
            << "median ms" << std::setw(10) << "min ms" << std::setw(14) << "mean loglik"
            << std::setw(7) << "iters" << std::setw(10) << "converged" << std::setw(9)
            << "ext/rej" << "starts\n";
  for (const int k : args.components) {
    for (const int n_init : args.n_inits) {
      const EmOptions options{.num_components = k,
                              .n_init = n_init,
                              .standardise_init = args.standardise_init,
                              .acceleration = args.acceleration,
                              .kernels = args.kernels,
                              .restart_selection = args.exhaustive
                                                       ? RestartSelection::kExhaustive
                                                       : RestartSelection::kRace,
                              .race_iterations = args.race_iterations,
                              .race_survivors = args.race_survivors};
      if (args.seeds > 0) {
        std::vector<double> logliks;
        try {
          for (int seed = 0; seed < args.seeds; ++seed) {
            RandomEngine rng(static_cast<std::uint64_t>(seed));
            logliks.push_back(FitGmm(rows, 3, options, rng).summary.mean_log_likelihood);
          }
        } catch (const Error& e) {
          std::cerr << "bopt-gmm-bench em: K = " << k << ", n_init = " << n_init << ": "
                    << e.what() << "\n";
          return 1;
        }
        double sum = 0.0;
        for (const double v : logliks) sum += v;
        std::sort(logliks.begin(), logliks.end());
        std::cout << "K " << k << " n_init " << n_init << " over " << args.seeds
                  << " seeds: median " << std::setprecision(9) << logliks[logliks.size() / 2]
                  << " mean " << sum / static_cast<double>(logliks.size()) << " min "
                  << logliks.front() << "\n";
        continue;
      }
      std::vector<double> milliseconds;
      double loglik = 0.0;
      int iterations = 0;
      bool converged = false;
      EmSummary last;
      try {
        for (int r = 0; r < args.repeats; ++r) {
          RandomEngine rng(kFitSeed);
          const auto begin = std::chrono::steady_clock::now();
          const EmResult result = FitGmm(rows, 3, options, rng);
          const auto end = std::chrono::steady_clock::now();
          milliseconds.push_back(std::chrono::duration<double, std::milli>(end - begin).count());
          loglik = result.summary.mean_log_likelihood;
          iterations = result.summary.iterations;
          converged = result.summary.converged;
          last = result.summary;
        }
      } catch (const Error& e) {
        std::cerr << "bopt-gmm-bench em: K = " << k << ", n_init = " << n_init << ": "
                  << e.what() << "\n";
        return 1;
      }
      std::sort(milliseconds.begin(), milliseconds.end());
      const double median = milliseconds[milliseconds.size() / 2];
      std::cout << std::setw(4) << k << std::setw(8) << n_init << std::setw(13) << std::fixed
                << std::setprecision(3) << median << std::setw(10) << milliseconds.front()
                << std::setw(14) << std::setprecision(6) << loglik << std::setw(7)
                << iterations << std::setw(10) << (converged ? "yes" : "no") << std::setw(9)
                << (std::to_string(last.extrapolations) + "/" +
                    std::to_string(last.extrapolations_rejected))
                << last.distinct_initialisations << "\n";
      std::cout.unsetf(std::ios::fixed);
    }
  }
  return 0;
}

}  // namespace boptgmm::bench
