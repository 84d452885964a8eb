// FitGmm: its options and summary, and the driver over restarts. The pieces
// live in files of their own: the inner loops per instruction set
// (em_kernels*.cc, chosen in em_cpu_dispatch.cc), the k-means start
// (kmeans.cc), one EM run (em_run.cc) with SQUAREM (squarem.cc), and restart
// racing (racing.cc).
#include "boptgmm/domain/em.h"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "boptgmm/domain/errors.h"
#include "em_run.h"
#include "racing.h"

namespace boptgmm {

bool EmOptions::IsValid(std::string* error) const {
  const auto fail = [error](const std::string& why) {
    if (error != nullptr) *error = why;
    return false;
  };
  std::ostringstream value;
  value.precision(17);
  if (num_components < 1) {
    return fail("num_components must be >= 1, got " + std::to_string(num_components));
  }
  if (max_iter < 1) return fail("max_iter must be >= 1, got " + std::to_string(max_iter));
  if (!(tol > 0.0) || !std::isfinite(tol)) {
    value << tol;
    return fail("tol must be finite and > 0, got " + value.str());
  }
  if (!(reg_covar >= 0.0) || !std::isfinite(reg_covar)) {
    value << reg_covar;
    return fail("reg_covar must be finite and >= 0, got " + value.str());
  }
  if (n_init < 1) return fail("n_init must be >= 1, got " + std::to_string(n_init));
  if (restart_selection != RestartSelection::kExhaustive &&
      restart_selection != RestartSelection::kRace) {
    return fail("restart_selection must be kExhaustive or kRace, got " +
                std::to_string(static_cast<int>(restart_selection)));
  }
  if (acceleration != EmAcceleration::kNone && acceleration != EmAcceleration::kSquarem) {
    return fail("acceleration must be kNone or kSquarem, got " +
                std::to_string(static_cast<int>(acceleration)));
  }
  if (kernels != EmKernels::kAuto && kernels != EmKernels::kBaseline &&
      kernels != EmKernels::kAvx2) {
    return fail("kernels must be kAuto, kBaseline or kAvx2, got " +
                std::to_string(static_cast<int>(kernels)));
  }
  if (race_iterations < 1) {
    return fail("race_iterations must be >= 1, got " + std::to_string(race_iterations));
  }
  if (race_survivors < 1) {
    return fail("race_survivors must be >= 1, got " + std::to_string(race_survivors));
  }
  return true;
}

std::string EmSummary::Report() const {
  std::ostringstream out;
  out.precision(10);
  out << "EM " << (converged ? "converged" : "did NOT converge") << " after " << iterations
      << " iteration" << (iterations == 1 ? "" : "s") << " (best initialisation: #" << best_init
      << ")\n";
  if (extrapolations + extrapolations_rejected + step_cuts_covariance + step_cuts_weights > 0) {
    out << "  SQUAREM: " << extrapolations << " extrapolation(s) kept, " << extrapolations_rejected
        << " rejected (log-likelihood fell), steps shortened " << step_cuts_covariance
        << "x for covariances and " << step_cuts_weights << "x for weights\n";
  }
  out << "  distinct k-means starts: " << distinct_initialisations << "\n";
  out << "  mean log-likelihood: " << mean_log_likelihood << "\n";
  out << "  BIC: " << bic << "\n";
  out << "  AIC: " << aic << "\n";
  if (log_likelihood_trace.size() >= 2) {
    out << "  log-likelihood: " << log_likelihood_trace.front() << " (k-means start) -> "
        << log_likelihood_trace.back() << "\n";
  }
  return out.str();
}

namespace {

void CheckSamples(const Eigen::MatrixXd& samples, int state_dim, const EmOptions& options) {
  if (state_dim < 1) {
    throw InvalidArgument("FitGmm: state_dim must be >= 1, got " + std::to_string(state_dim));
  }
  if (samples.cols() != 2 * static_cast<Eigen::Index>(state_dim)) {
    throw InvalidArgument("FitGmm: samples have " + std::to_string(samples.cols()) +
                          " columns, expected 2 x state_dim = " + std::to_string(2 * state_dim));
  }
  if (samples.rows() < options.num_components) {
    throw InvalidArgument("FitGmm: " + std::to_string(samples.rows()) +
                          " samples cannot fit K = " + std::to_string(options.num_components) +
                          " components (need N >= K)");
  }
  for (Eigen::Index c = 0; c < samples.cols(); ++c) {
    for (Eigen::Index r = 0; r < samples.rows(); ++r) {
      if (!std::isfinite(samples(r, c))) {
        throw InvalidArgument("FitGmm: sample " + std::to_string(r) + ", column " +
                              std::to_string(c) + " is not finite");
      }
    }
  }
}

}  // namespace

EmResult FitGmm(const Eigen::MatrixXd& samples, int state_dim, const EmOptions& options,
                RandomEngine& rng) {
  std::string why;
  if (!options.IsValid(&why)) throw InvalidArgument("FitGmm: invalid EmOptions: " + why);
  CheckSamples(samples, state_dim, options);

  // One draw seeds every restart's own stream, so restart r's result depends
  // only on (engine state, r), never on the order restarts are run in.
  const std::uint64_t base_seed = rng();
  em_internal::EmRun run(samples, options);
  std::vector<em_internal::RunOutcome> runs;
  runs.reserve(static_cast<std::size_t>(options.n_init));
  const int burn_in = em_internal::BurnInIterations(options);
  // k-means partitions already run. EM from the same labels and centres is
  // the same computation, bit for bit, so a repeat can only tie and ties go
  // to the earlier restart: skipping it changes no result, only the time.
  std::vector<std::vector<Eigen::Index>> seen_labels;
  std::vector<Eigen::MatrixXd> seen_centres;
  int distinct = 0;
  for (int r = 0; r < options.n_init; ++r) {
    RandomEngine stream(DeriveSeed(base_seed, static_cast<std::uint64_t>(r)));
    run.Initialise(stream);
    bool repeated = false;
    for (std::size_t s = 0; s < seen_labels.size() && !repeated; ++s) {
      repeated = seen_labels[s] == run.labels() && seen_centres[s] == run.centres();
    }
    if (repeated) {
      em_internal::RunOutcome skipped;
      skipped.restart = r;
      skipped.finished = true;
      runs.push_back(std::move(skipped));
      continue;
    }
    ++distinct;
    // Only a later restart can repeat this one.
    if (r + 1 < options.n_init) {
      seen_labels.push_back(run.labels());
      seen_centres.push_back(run.centres());
    }
    runs.push_back(run.Start(r, burn_in));
  }
  if (em_internal::RacesRestarts(options)) em_internal::DecideRace(run, runs, options);
  int best_init = -1;
  for (int r = 0; r < options.n_init; ++r) {
    const em_internal::RunOutcome& outcome = runs[static_cast<std::size_t>(r)];
    if (outcome.trace.empty()) continue;
    // Strictly better only: ties keep the earliest restart.
    if (best_init < 0 ||
        outcome.trace.back() > runs[static_cast<std::size_t>(best_init)].trace.back()) {
      best_init = r;
    }
  }
  em_internal::RunOutcome& best = runs[static_cast<std::size_t>(best_init)];

  const em_internal::Mixture& m = best.mixture;
  const int k_count = options.num_components;
  std::vector<Eigen::VectorXd> means;
  means.reserve(static_cast<std::size_t>(k_count));
  for (int k = 0; k < k_count; ++k) means.emplace_back(m.means.col(k));

  EmSummary summary;
  summary.converged = best.converged;
  summary.iterations = best.iterations;
  summary.mean_log_likelihood = best.trace.back();
  summary.best_init = best_init;
  summary.extrapolations = best.extrapolations;
  summary.extrapolations_rejected = best.extrapolations_rejected;
  summary.step_cuts_covariance = best.step_cuts_covariance;
  summary.step_cuts_weights = best.step_cuts_weights;
  summary.distinct_initialisations = distinct;
  const double n = static_cast<double>(samples.rows());
  const double d = static_cast<double>(samples.cols());
  const double p = k_count * d * (d + 1.0) / 2.0 + k_count * d + k_count - 1.0;
  summary.bic = -2.0 * n * summary.mean_log_likelihood + p * std::log(n);
  summary.aic = -2.0 * n * summary.mean_log_likelihood + 2.0 * p;
  summary.log_likelihood_trace = std::move(best.trace);

  return EmResult{Gmm(m.weights, std::move(means), m.covariances, state_dim),
                  std::move(summary)};
}

}  // namespace boptgmm
