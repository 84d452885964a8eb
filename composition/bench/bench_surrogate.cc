// `bopt-gmm-bench surrogate`: cost of the optimiser's numerical core — the
// random-forest fit and prediction at the sizes the optimiser meets, the
// acquisition functions per evaluation, and the scrambled Sobol design.

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <iomanip>
#include <iostream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "bench_args.h"
#include "bench_commands.h"
#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/optimizer/acquisition.h"
#include "boptgmm/domain/optimizer/random_forest.h"
#include "boptgmm/domain/optimizer/sobol.h"
#include "boptgmm/domain/random.h"

namespace boptgmm::bench {
namespace {

constexpr std::uint64_t kDataSeed = 20240611;
constexpr std::uint64_t kFitSeed = 5;

struct Size {
  int n;
  int d;
};

struct Arguments {
  int repeats = 30;
  int points = 20000;
};

void PrintHelp() {
  std::cout << "usage: bopt-gmm-bench surrogate [--repeats N] [--points M]\n\n"
               "Times RandomForest::Fit (SMAC's HPO settings: 10 trees, bootstrap, all\n"
               "features, log_y) on N x D inputs in the unit cube with encoded costs, for\n"
               "(N, D) in {(50, 10), (200, 50), (500, 70)} and two cost kinds: 'smooth'\n"
               "(a continuous function) and '9-level' (100 * (1 - k/8), as 8-episode success\n"
               "rates give). Prints median and minimum fit time over N repeats (default 30)\n"
               "and the prediction time per point over M random points (default 20000),\n"
               "through Predict and PredictMany (fastest of 7 passes), then EI / log-EI\n"
               "and Sobol timings (fastest of 7). All times are processor time.\n";
}

// Returns 0 to run, or an exit code (help printed, or a usage error).
int Parse(int argc, char** argv, Arguments* args) {
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--help" || flag == "-h") {
      PrintHelp();
      return -1;
    }
    if (i + 1 >= argc) {
      std::cerr << "bopt-gmm-bench surrogate: " << flag << " needs a value\n";
      return 2;
    }
    const char* value = argv[++i];
    int number = 0;
    if (flag == "--repeats" && ParseInt(value, 1, 100000000, &number)) {
      args->repeats = number;
    } else if (flag == "--points" && ParseInt(value, 1, 100000000, &number)) {
      args->points = number;
    } else {
      std::cerr << "bopt-gmm-bench surrogate: bad option or value: " << flag << " " << value
                << "\n";
      return 2;
    }
  }
  return 0;
}

Eigen::MatrixXd UniformMatrix(RandomEngine& rng, int rows, int cols) {
  Eigen::MatrixXd m(rows, cols);
  for (int j = 0; j < cols; ++j) {
    for (int i = 0; i < rows; ++i) m(i, j) = UniformUnit(rng);
  }
  return m;
}

// Raw costs in [0, 100]: a smooth bowl, or the same bowl as a success rate
// over 8 episodes (9 levels, so many ties and pure nodes, as in the task).
Eigen::VectorXd Costs(const Eigen::MatrixXd& x, bool levelled) {
  Eigen::VectorXd costs(x.rows());
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    const double distance = (x.row(i).array() - 0.3).square().mean();
    const double success = std::exp(-12.0 * distance);
    costs(i) = levelled ? 100.0 * (1.0 - std::floor(8.0 * success + 0.5) / 8.0)
                        : 100.0 * (1.0 - success);
  }
  return costs;
}

// Processor time of this (single-threaded) process: the machines this runs
// on are shared, and wall time would mostly measure the other tenants.
double CpuSeconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

template <typename F>
double NanosecondsPer(int count, F&& body) {
  const double begin = CpuSeconds();
  body();
  return 1e9 * (CpuSeconds() - begin) / count;
}

// The fastest of `passes` runs: on a shared machine the minimum is the
// estimate least disturbed by other processes.
template <typename F>
double FastestNanosecondsPer(int passes, int count, F&& body) {
  double fastest = NanosecondsPer(count, body);
  for (int p = 1; p < passes; ++p) fastest = std::min(fastest, NanosecondsPer(count, body));
  return fastest;
}

constexpr int kPasses = 7;

}  // namespace

int RunSurrogate(int argc, char** argv) {
  Arguments args;
  if (const int code = Parse(argc, argv, &args); code != 0) return code < 0 ? 0 : code;

  const Size sizes[] = {{50, 10}, {200, 50}, {500, 70}};
  const RandomForestOptions options;  // SMAC's HPO facade
  double sink = 0.0;                  // keeps timed results observable

  std::cout << "RandomForest: 10 trees, bootstrap, all features, log_y; " << args.repeats
            << " samples of 10 fits per row, " << args.points
            << " prediction points; processor time\n";
  std::cout << std::left << std::setw(6) << "N" << std::setw(5) << "D" << std::setw(9)
            << "costs" << std::setw(12) << "fit med ms" << std::setw(12) << "fit min ms"
            << std::setw(12) << "nodes/tree" << std::setw(15) << "Predict ns/pt"
            << "PredictMany ns/pt\n";
  try {
    for (const Size& size : sizes) {
      for (const bool levelled : {false, true}) {
        RandomEngine data_rng(kDataSeed);
        const Eigen::MatrixXd x = UniformMatrix(data_rng, size.n, size.d);
        const Eigen::VectorXd y = EncodeCostsLogScaled(Costs(x, levelled));
        const Eigen::MatrixXd queries = UniformMatrix(data_rng, args.points, size.d);

        std::vector<double> fit_ms;
        RandomForest forest;
        for (int r = 0; r < args.repeats; ++r) {
          RandomEngine rng(kFitSeed + static_cast<std::uint64_t>(r));
          // Ten fits per sample lift the time far above the clock's resolution.
          fit_ms.push_back(1e-6 * NanosecondsPer(10, [&] {
            for (int k = 0; k < 10; ++k) forest = RandomForest::Fit(x, y, options, rng);
          }));
        }
        std::sort(fit_ms.begin(), fit_ms.end());

        // Predict on contiguous points (columns of the transpose).
        const Eigen::MatrixXd columns = queries.transpose();
        const double predict_ns = FastestNanosecondsPer(kPasses, args.points, [&] {
          for (int i = 0; i < args.points; ++i) sink += forest.Predict(columns.col(i)).mean;
        });
        Eigen::VectorXd mean, variance;
        const double many_ns = FastestNanosecondsPer(kPasses, args.points, [&] {
          forest.PredictMany(queries, &mean, &variance);
        });
        sink += mean.sum();

        std::cout << std::setw(6) << size.n << std::setw(5) << size.d << std::setw(9)
                  << (levelled ? "9-level" : "smooth") << std::fixed << std::setprecision(3)
                  << std::setw(12) << fit_ms[fit_ms.size() / 2] << std::setw(12)
                  << fit_ms.front() << std::setprecision(1) << std::setw(12)
                  << static_cast<double>(forest.num_nodes()) / forest.num_trees()
                  << std::setw(15) << predict_ns << many_ns << "\n";
        std::cout.unsetf(std::ios::fixed);
      }
    }

    // Acquisition functions over a spread of (v, σ): near the incumbent and
    // far in the tail where EI underflows.
    const int evaluations = std::max(args.points, 100000);
    RandomEngine rng(kDataSeed + 1);
    std::vector<double> means(evaluations);
    std::vector<double> stddevs(evaluations);
    for (int i = 0; i < evaluations; ++i) {
      stddevs[i] = std::pow(10.0, -3.0 + 3.0 * UniformUnit(rng));
      means[i] = -2.0 + 6.0 * UniformUnit(rng);
    }
    const double ei_ns = FastestNanosecondsPer(kPasses, evaluations, [&] {
      for (int i = 0; i < evaluations; ++i) {
        sink += ExpectedImprovementLog(-1.0, means[i], stddevs[i]);
      }
    });
    const double log_ei_ns = FastestNanosecondsPer(kPasses, evaluations, [&] {
      for (int i = 0; i < evaluations; ++i) {
        sink += LogExpectedImprovementLog(-1.0, means[i], stddevs[i]);
      }
    });
    std::cout << "\nacquisition, " << evaluations
              << " evaluations (eta = -1, mu in [-2, 4], sigma in [1e-3, 1]):\n"
              << std::fixed << std::setprecision(1) << "  ExpectedImprovementLog     "
              << ei_ns << " ns\n  LogExpectedImprovementLog  " << log_ei_ns << " ns\n";
    std::cout.unsetf(std::ios::fixed);

    std::cout << "\nScrambledSobol:\n";
    for (const Size& size : sizes) {
      RandomEngine sobol_rng(kDataSeed);
      const double us = 1e-3 * FastestNanosecondsPer(kPasses, 1, [&] {
        sink += ScrambledSobol(size.d, size.n, sobol_rng).sum();
      });
      std::cout << "  " << size.n << " x " << size.d << " points  " << std::fixed
                << std::setprecision(1) << us << " us\n";
      std::cout.unsetf(std::ios::fixed);
    }
  } catch (const Error& e) {
    std::cerr << "bopt-gmm-bench surrogate: " << e.what() << "\n";
    return 1;
  }
  std::cout << "\n(checksum " << sink << ")\n";
  return 0;
}

}  // namespace boptgmm::bench
