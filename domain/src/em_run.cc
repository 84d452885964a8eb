#include "em_run.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "boptgmm/domain/errors.h"

namespace boptgmm::em_internal {
namespace {

constexpr double kLogTwoPi = 1.8378770664093454835606594728112;
constexpr double kEpsilon = std::numeric_limits<double>::epsilon();
// Added to every component's responsibility mass before the weights are
// formed (as scikit-learn does), so no weight is exactly zero and log w_k stays finite.
constexpr double kWeightFloorMass = 10.0 * kEpsilon;
// A Cholesky pivot L_ii² below (kNoiseFloor · max_n |x_ni|)² is rounding
// noise, not variance: the component has collapsed onto a subspace.
constexpr double kNoiseFloor = 64.0 * kEpsilon;

}  // namespace

EmRun::EmRun(const Eigen::MatrixXd& samples, const EmOptions& options)
    : x_(samples),
      options_(options),
      n_(samples.rows()),
      n_padded_((samples.rows() + kTile - 1) / kTile * kTile),
      d_(samples.cols()),
      k_(options.num_components),
      kernels_(SelectKernels(ChooseKernelIsa(options.kernels), static_cast<int>(d_))),
      resp_(n_padded_, k_),
      row_max_(n_padded_),
      row_sum_(n_padded_),
      kmeans_(samples, n_padded_, k_, options.standardise_init, kernels_.nearest_centres),
      first_(d_),
      second_(Packed(static_cast<int>(d_), 0)),
      reference_(d_),
      llt_(d_) {
  // K^block < 2^1000, so a product of `block` sums in [1, K] stays finite.
  log_block_ = k_ == 1 ? n_ : std::max<Eigen::Index>(
                                  1, static_cast<Eigen::Index>(
                                         1000.0 / std::log2(static_cast<double>(k_))));
  block_products_.resize((n_ + log_block_ - 1) / log_block_);
  // Padding rows repeat the last sample (finite) and always get zero responsibility.
  // When N is a whole number of tiles the caller's matrix is used as it is.
  if (n_padded_ == n_) {
    x_data_ = samples.data();
  } else {
    x_padded_.resize(n_padded_, d_);
    x_padded_.topRows(n_) = samples;
    for (Eigen::Index n = n_; n < n_padded_; ++n) x_padded_.row(n) = samples.row(n_ - 1);
    x_data_ = x_padded_.data();
  }
  // Only SQUAREM evaluates candidates into a second buffer.
  if (options.acceleration == EmAcceleration::kSquarem) resp_trial_.resize(n_padded_, k_);
  if (kernels_.scratch_tiles > 0) scratch_.resize(kernels_.scratch_tiles);
  // Rounding-noise floor for Cholesky pivots, per coordinate.
  pivot_floor_ =
      (kNoiseFloor * x_.cwiseAbs().colwise().maxCoeff().transpose().array()).square().matrix();
  mixture_.weights.resize(k_);
  mixture_.means.resize(d_, k_);
  mixture_.covariances.assign(static_cast<std::size_t>(k_), Eigen::MatrixXd(d_, d_));
  mixture_.factors.assign(static_cast<std::size_t>(k_), Eigen::MatrixXd(d_, d_));
  mixture_.inverse_pivots.resize(d_, k_);
  mixture_.log_norms.resize(k_);
  mass_.resize(k_);
  log_weights_.resize(k_);
  // SQUAREM measures steps in units of the data (column standard
  // deviations), so the step length does not depend on the units of s and ṡ.
  if (options.acceleration == EmAcceleration::kSquarem) {
    inverse_scale_ =
        ((samples.rowwise() - kmeans_.offset().transpose()).colwise().squaredNorm().transpose() /
         static_cast<double>(n_))
            .cwiseSqrt();
    for (Eigen::Index i = 0; i < d_; ++i) {
      inverse_scale_(i) = inverse_scale_(i) > 0.0 ? 1.0 / inverse_scale_(i) : 1.0;
    }
    shifted_.resize(d_, d_);
  }
}

void EmRun::Initialise(RandomEngine& rng) {
  // The running sums of k-means++ seeding live in resp_, its distances in the
  // E-step's two per-sample vectors: all are rewritten before EM reads them.
  kmeans_.Run(rng, resp_.data(), row_max_, row_sum_);
}

RunOutcome EmRun::Start(int restart, int limit) {
  restart_ = restart;
  RunOutcome outcome;
  outcome.restart = restart;

  // The first M-step from the hard k-means labels.
  resp_.setZero();
  const std::vector<Eigen::Index>& labels = kmeans_.labels();
  for (Eigen::Index n = 0; n < n_; ++n) resp_(n, labels[static_cast<std::size_t>(n)]) = 1.0;
  for (Eigen::Index k = 0; k < k_; ++k) {
    // A cluster left empty keeps its centre and gets reg_covar·I (what the
    // M-step yields for zero responsibility); see MStep.
    mixture_.covariances[static_cast<std::size_t>(k)].setZero();
    mixture_.covariances[static_cast<std::size_t>(k)].diagonal().setConstant(
        options_.reg_covar);
  }
  mixture_.means =
      (kmeans_.centres().array().colwise() * kmeans_.scale().array()).colwise() +
      kmeans_.offset().array();
  MStep();
  Factorise(0);
  outcome.trace.push_back(EStep(0, /*strict=*/true));
  Advance(outcome, limit);
  return outcome;
}

void EmRun::Resume(RunOutcome& outcome, int limit) {
  if (outcome.finished) return;
  restart_ = outcome.restart;
  mixture_ = outcome.mixture;
  resp_ = outcome.resp;
  cycle_start_ = outcome.cycle_start;
  cycle_middle_ = outcome.cycle_middle;
  if (outcome.undo_pending) {
    saved_ = outcome.undo_mixture;
    resp_trial_ = outcome.undo_resp;
  }
  Advance(outcome, limit);
}

void EmRun::Advance(RunOutcome& outcome, int limit) {
  const bool accelerate = options_.acceleration == EmAcceleration::kSquarem;
  while (!outcome.finished && outcome.iterations < limit) {
    // SQUAREM cycle: θ0 → EM → θ1 → EM → θ2, then try the extrapolation.
    // Until an extrapolation is kept the path is plain EM's, and so is the
    // tol test (per EM step). After one, the cycle is the accelerated
    // iteration and tol is tested on its whole change: an EM step right
    // after a long extrapolated step can change little although the fit is
    // still far from converged, and stopping there ended below plain EM.
    // Once tol is met only the one closing EM step remains.
    if (accelerate && outcome.undone < kMaxUndone && !outcome.converged) {
      if (outcome.phase == 2) {
        outcome.phase = 0;
        Extrapolate(outcome);
        const double cycle_start_value =
            outcome.trace[static_cast<std::size_t>(outcome.cycle_start_entry)];
        if (outcome.extrapolations > 0) {
          outcome.converged = outcome.trace.back() - cycle_start_value < options_.tol;
        }
        continue;
      }
      if (outcome.phase == 0) {
        cycle_start_ = mixture_;
        outcome.cycle_start_entry = static_cast<int>(outcome.trace.size()) - 1;
      } else {
        cycle_middle_ = mixture_;
      }
      ++outcome.phase;
      EmStep(outcome, /*test_tol=*/outcome.extrapolations == 0);
      CheckLastExtrapolation(outcome);
      continue;
    }
    EmStep(outcome, /*test_tol=*/true);
    CheckLastExtrapolation(outcome);
  }
  outcome.mixture = mixture_;
  if (outcome.finished) {
    outcome.resp.resize(0, 0);
    outcome.cycle_start = Mixture{};
    outcome.cycle_middle = Mixture{};
  } else {
    outcome.resp = resp_;
    outcome.cycle_start = cycle_start_;
    outcome.cycle_middle = cycle_middle_;
    if (outcome.undo_pending) {
      outcome.undo_mixture = saved_;
      outcome.undo_resp = resp_trial_;
    }
  }
}

void EmRun::EmStep(RunOutcome& outcome, bool test_tol) {
  const int iteration = outcome.iterations + 1;
  const double previous = outcome.trace.back();
  MStep();
  Factorise(iteration);
  const double current = EStep(iteration, /*strict=*/true);
  outcome.trace.push_back(current);
  outcome.iterations = iteration;
  if (outcome.converged) {
    outcome.finished = true;
  } else {
    if (test_tol) outcome.converged = std::abs(current - previous) < options_.tol;
    outcome.finished = iteration >= options_.max_iter;
  }
}

double EmRun::EStep(int iteration, bool strict) {
  const int d = static_cast<int>(d_);
  for (Eigen::Index k = 0; k < k_; ++k) {
    kernels_.log_densities(x_data_, n_padded_, d, mixture_.means.col(k).data(),
                   mixture_.factors[static_cast<std::size_t>(k)].data(),
                   mixture_.inverse_pivots.col(k).data(), mixture_.log_norms(k),
                   resp_.col(k).data(), scratch_.data());
  }
  // Log-sum-exp over components and the responsibilities, in one pass.
  kernels_.log_sum_exp(resp_.data(), n_padded_, k_, row_max_.data(), row_sum_.data());
  // Σ_n log p(x_n) = Σ_n max_n + Σ_n log s_n with s_n = Σ_k exp(· − max_n)
  // in [1, K]. The second sum is taken as log Π s_n over blocks short
  // enough that the product cannot overflow: one log per block, not per sample.
  double total = row_max_.head(n_).sum();
  for (Eigen::Index start = 0; start < n_; start += log_block_) {
    block_products_(start / log_block_) =
        row_sum_.segment(start, std::min(log_block_, n_ - start)).prod();
  }
  total += block_products_.array().log().sum();
  for (Eigen::Index k = 0; k < k_; ++k) resp_.col(k).tail(n_padded_ - n_).setZero();
  if (strict && !std::isfinite(total)) {
    std::ostringstream out;
    out << "FitGmm: the log-likelihood is not finite at EM iteration " << iteration
        << " of initialisation " << restart_
        << " (samples too far from every component for double precision); rescale the data, "
           "raise reg_covar (now "
        << options_.reg_covar << ") or lower K (now " << k_ << ")";
    throw NumericalError(out.str());
  }
  return total / static_cast<double>(n_);
}

void EmRun::MStep() {
  const int d = static_cast<int>(d_);
  for (Eigen::Index k = 0; k < k_; ++k) {
    // Moments about the previous mean: one pass, and accurate because the
    // mean moves little (see the check below).
    reference_ = mixture_.means.col(k);
    double mass = 0.0;
    kernels_.moments(x_data_, n_padded_, d, resp_.col(k).data(), reference_.data(), &mass,
             first_.data(), second_.data(), scratch_.data());
    mass_(k) = mass;
    if (!(mass >= std::numeric_limits<double>::min())) continue;
    // Σ = second/mass − δδᵀ with δ = first/mass cancels badly once the mean
    // moved by more than a standard deviation in some coordinate; then
    // recentre on the new mean and accumulate again.
    bool recentre = false;
    for (int i = 0; i < d; ++i) {
      const double shift = first_(i) / mass;
      recentre = recentre || shift * shift > second_(Packed(i, i)) / mass - shift * shift;
    }
    if (recentre) {
      reference_ += first_ / mass;
      kernels_.moments(x_data_, n_padded_, d, resp_.col(k).data(), reference_.data(), &mass,
               first_.data(), second_.data(), scratch_.data());
    }
    Eigen::MatrixXd& sigma = mixture_.covariances[static_cast<std::size_t>(k)];
    for (int i = 0; i < d; ++i) {
      const double shift_i = first_(i) / mass;
      mixture_.means(i, k) = reference_(i) + shift_i;
      for (int j = 0; j <= i; ++j) {
        const double value = second_(Packed(i, j)) / mass - shift_i * (first_(j) / mass);
        sigma(i, j) = value;
        sigma(j, i) = value;
      }
      sigma(i, i) += options_.reg_covar;
    }
  }
  const double total = (mass_.array() + kWeightFloorMass).sum();
  mixture_.weights = (mass_.array() + kWeightFloorMass) / total;
}

void EmRun::Factorise(int iteration) {
  const Eigen::Index failed = FactoriseAll();
  if (failed >= 0) FailCollapsed(failed, iteration);
}

Eigen::Index EmRun::FactoriseAll() {
  log_weights_ = mixture_.weights.array().log().matrix();
  for (Eigen::Index k = 0; k < k_; ++k) {
    const Eigen::MatrixXd& sigma = mixture_.covariances[static_cast<std::size_t>(k)];
    llt_.compute(sigma);
    Eigen::MatrixXd& factor = mixture_.factors[static_cast<std::size_t>(k)];
    factor = llt_.matrixLLT();
    bool ok = llt_.info() == Eigen::Success;
    for (Eigen::Index i = 0; ok && i < d_; ++i) {
      const double pivot = factor(i, i);
      ok = std::isfinite(pivot) && pivot * pivot > pivot_floor_(i);
    }
    if (!ok) return k;
    // Eigen's vectorised log rather than std::log: the same bits on every
    // x86-64 machine, whatever libm variant the platform dispatches to.
    const auto pivots = factor.diagonal().array();
    mixture_.inverse_pivots.col(k) = pivots.inverse().matrix();
    const double log_det = 2.0 * pivots.log().sum();
    mixture_.log_norms(k) =
        log_weights_(k) - 0.5 * (static_cast<double>(d_) * kLogTwoPi + log_det);
  }
  return -1;
}

void EmRun::FailCollapsed(Eigen::Index k, int iteration) const {
  std::ostringstream out;
  out.precision(6);
  out << "FitGmm: the covariance of component " << k
      << " is not positive definite after adding reg_covar = " << options_.reg_covar << " ("
      << (iteration == 0 ? std::string("right after the k-means initialisation")
                         : "at EM iteration " + std::to_string(iteration))
      << " of initialisation " << restart_ << "; the component holds " << mass_(k)
      << " samples' worth of responsibility): the data are degenerate for K = " << k_
      << " components (repeated or collinear samples). Raise reg_covar or lower K.";
  throw NumericalError(out.str());
}

}  // namespace boptgmm::em_internal
