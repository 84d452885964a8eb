// `bopt-gmm-bench gmr`: time per GmrPolicy::Evaluate query for |S| = 3 and
// K components, for the fixed-size kernel and the general kernel (the same
// model compiled with GmrEvaluationPath::kGeneral, so both answer the same
// queries), each with and without the optional outputs, and the number of
// heap allocations inside the timed loops.

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <iomanip>
#include <iostream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "bench_commands.h"
#include "boptgmm/domain/gmm.h"
#include "boptgmm/domain/gmr.h"
#include "boptgmm/domain/random.h"
// The test suite's malloc/operator new counter, compiled into this program too.
#include "allocation_counter.h"
#include "random_gmm.h"

namespace boptgmm::bench {
namespace {

constexpr std::uint64_t kModelSeed = 20240611;
constexpr int kStateDim = 3;
// Distinct query points, cycled through (a power of two: the index is masked).
constexpr int kPoints = 1024;

struct Options {
  long queries = 200000;
  int repeats = 11;
  std::vector<int> components = {3, 5, 7};
};

void PrintHelp(std::ostream& out) {
  out << "usage: bopt-gmm-bench gmr [--queries N] [--repeats R] [--components K...]\n"
         "  --queries N      queries per timed repeat (default 200000)\n"
         "  --repeats R      timed repeats; the median is reported (default 11)\n"
         "  --components K.. numbers of components (default 3 5 7)\n";
}

// Returns false (after printing why) on a bad command line.
bool ParseOptions(int argc, char** argv, Options* options, bool* help) {
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto next_number = [&](long minimum, long* value) {
      if (i + 1 >= argc) return false;
      char* end = nullptr;
      *value = std::strtol(argv[++i], &end, 10);
      return end != argv[i] && *end == '\0' && *value >= minimum;
    };
    auto bad_value = [&]() {
      std::cerr << "bopt-gmm-bench gmr: " << arg << " needs integers >= 1\n";
      return false;
    };
    long value = 0;
    if (arg == "--help" || arg == "-h") {
      *help = true;
    } else if (arg == "--queries") {
      if (!next_number(1, &value)) return bad_value();
      options->queries = value;
    } else if (arg == "--repeats") {
      if (!next_number(1, &value) || value > 100000) return bad_value();
      options->repeats = static_cast<int>(value);
    } else if (arg == "--components") {
      options->components.clear();
      while (i + 1 < argc && argv[i + 1][0] != '-') {
        if (!next_number(1, &value) || value > 1000) return bad_value();
        options->components.push_back(static_cast<int>(value));
      }
      if (options->components.empty()) return bad_value();
    } else {
      std::cerr << "bopt-gmm-bench gmr: unknown option '" << arg << "'\n";
      return false;
    }
  }
  return true;
}

struct Timing {
  // Wall time (steady_clock) per query.
  double median_ns = 0.0;
  // Process CPU time (std::clock) per query: excludes time spent descheduled,
  // which dominates wall-clock medians on a loaded machine.
  double median_cpu_ns = 0.0;
  double min_ns = 0.0;
  double max_ns = 0.0;
  std::int64_t allocations = 0;
  long failures = 0;
};

Timing TimeEvaluate(const GmrPolicy& policy, const Eigen::MatrixXd& points, bool all_outputs,
                    const Options& options, double* sink) {
  GmrWorkspace workspace = policy.MakeWorkspace();
  Eigen::VectorXd velocity(kStateDim);
  Eigen::VectorXd responsibilities(policy.num_components());
  Eigen::MatrixXd covariance(kStateDim, kStateDim);
  Eigen::MatrixXd jacobian(kStateDim, kStateDim);
  GmrOutputs outputs;
  if (all_outputs) {
    outputs = {.responsibilities = &responsibilities,
               .conditional_covariance = &covariance,
               .jacobian = &jacobian};
  }
  Timing timing;
  std::vector<double> per_query_ns;
  std::vector<double> per_query_cpu_ns;
  // One untimed pass warms caches and branch predictors.
  for (int i = 0; i < kPoints; ++i) {
    timing.failures += policy.Evaluate(points.col(i), workspace, velocity, outputs) !=
                       GmrStatus::kOk;
  }
  for (int repeat = 0; repeat < options.repeats; ++repeat) {
    double local_sink = 0.0;
    long failures = 0;
    testing::ScopedAllocationCount count;
    const std::clock_t cpu_start = std::clock();
    const auto start = std::chrono::steady_clock::now();
    for (long q = 0; q < options.queries; ++q) {
      failures += policy.Evaluate(points.col(q & (kPoints - 1)), workspace, velocity, outputs) !=
                  GmrStatus::kOk;
      local_sink += velocity(0);
    }
    const auto stop = std::chrono::steady_clock::now();
    const std::clock_t cpu_stop = std::clock();
    count.Stop();
    timing.allocations += count.count();
    timing.failures += failures;
    *sink += local_sink;
    per_query_ns.push_back(std::chrono::duration<double, std::nano>(stop - start).count() /
                           static_cast<double>(options.queries));
    per_query_cpu_ns.push_back(1e9 * static_cast<double>(cpu_stop - cpu_start) / CLOCKS_PER_SEC /
                               static_cast<double>(options.queries));
  }
  std::sort(per_query_ns.begin(), per_query_ns.end());
  timing.median_ns = per_query_ns[per_query_ns.size() / 2];
  timing.min_ns = per_query_ns.front();
  timing.max_ns = per_query_ns.back();
  std::sort(per_query_cpu_ns.begin(), per_query_cpu_ns.end());
  timing.median_cpu_ns = per_query_cpu_ns[per_query_cpu_ns.size() / 2];
  return timing;
}

}  // namespace

int RunGmr(int argc, char** argv) {
  Options options;
  bool help = false;
  if (!ParseOptions(argc, argv, &options, &help)) {
    PrintHelp(std::cerr);
    return 2;
  }
  if (help) {
    PrintHelp(std::cout);
    return 0;
  }

  std::cout << "GMR evaluation, |S| = " << kStateDim << ", " << options.queries
            << " queries per repeat over " << kPoints << " fixed points, median of "
            << options.repeats << " repeats (model seed " << kModelSeed << ")\n"
            << "fixed = 3x3 fixed-size kernel; general = same model compiled with "
               "GmrEvaluationPath::kGeneral\n"
            << "outputs: none = velocity only; all = + responsibilities, covariance, Jacobian\n"
            << "ns = wall time per query (steady_clock); cpu ns = median process CPU time per "
               "query\n\n";
  std::cout << std::left << std::setw(4) << "K" << std::setw(9) << "path" << std::setw(9)
            << "outputs" << std::right << std::setw(12) << "median ns" << std::setw(10) << "min ns"
            << std::setw(10) << "max ns" << std::setw(12) << "cpu ns" << std::setw(13)
            << "allocations" << "\n";
  double sink = 0.0;
  bool failed = false;
  for (const int k : options.components) {
    RandomEngine rng(DeriveSeed(kModelSeed, static_cast<std::uint64_t>(k)));
    const Gmm gmm = testing::RandomSkillGmm(rng, k, kStateDim);
    Eigen::MatrixXd points(kStateDim, kPoints);
    for (int j = 0; j < kPoints; ++j) {
      for (int i = 0; i < kStateDim; ++i) points(i, j) = 0.3 * UniformUnit(rng) - 0.15;
    }
    const GmrPolicy fixed(gmm);
    const GmrPolicy general(gmm, GmrEvaluationPath::kGeneral);
    struct Variant {
      const char* path;
      const GmrPolicy* policy;
      bool all_outputs;
    };
    for (const Variant& v : {Variant{"fixed", &fixed, false}, Variant{"general", &general, false},
                             Variant{"fixed", &fixed, true}, Variant{"general", &general, true}}) {
      const Timing t = TimeEvaluate(*v.policy, points, v.all_outputs, options, &sink);
      failed = failed || t.failures != 0 || t.allocations != 0;
      std::cout << std::left << std::setw(4) << k << std::setw(9) << v.path << std::setw(9)
                << (v.all_outputs ? "all" : "none") << std::right << std::fixed
                << std::setprecision(1) << std::setw(12) << t.median_ns << std::setw(10)
                << t.min_ns << std::setw(10) << t.max_ns << std::setw(12) << t.median_cpu_ns
                << std::setw(13) << t.allocations
                << (t.failures ? "  (non-kOk statuses!)" : "") << "\n";
    }
  }
  // Printing the sum keeps the evaluations from being optimised away.
  std::cout << "\n(checksum " << std::setprecision(6) << sink << ")\n";
  return failed ? 1 : 0;
}

}  // namespace boptgmm::bench
