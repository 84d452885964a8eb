// SQUAREM (Varadhan & Roland 2008, scheme S3) on top of EM: extrapolation
// after every two EM steps, the step-length cuts that keep it a valid
// mixture, and the undo of an extrapolation the next EM step disowns.
#include <cmath>
#include <cstddef>

#include "em_run.h"

namespace boptgmm::em_internal {
namespace {

// How often an extrapolated step that leaves the valid parameters is
// shortened (α ← (α − 1)/2, halfway towards the plain EM point) before EM
// goes on from the plain EM point instead.
constexpr int kMaxStepCuts = 3;
// Extrapolated candidates whose log-likelihood is computed per cycle; a
// candidate below the plain EM point is retried once with the step shortened
// the same way (each try costs an E-step).
constexpr int kMaxEvaluations = 2;
// The relative fall of the log-likelihood after a kept extrapolation that
// counts as one to undo (see kMaxUndone in em_run.h).
constexpr double kUndoSlack = 1e-12;

}  // namespace

void EmRun::CheckLastExtrapolation(RunOutcome& outcome) {
  if (!outcome.undo_pending) return;
  outcome.undo_pending = false;
  const double before = outcome.trace[outcome.trace.size() - 2];
  if (outcome.trace.back() >= before - kUndoSlack * std::abs(before)) return;
  mixture_ = saved_;
  resp_.swap(resp_trial_);
  outcome.trace.resize(outcome.trace.size() - 2);
  outcome.iterations -= 2;
  --outcome.extrapolations;
  ++outcome.undone;
  outcome.converged = false;
  outcome.finished = false;
  outcome.phase = 0;
}

void EmRun::Extrapolate(RunOutcome& outcome) {
  const Mixture& t0 = cycle_start_;
  const Mixture& t1 = cycle_middle_;
  const Mixture& t2 = mixture_;
  double rr = 0.0;
  double vv = 0.0;
  const auto add = [&rr, &vv](double a0, double a1, double a2, double scale) {
    const double r = (a1 - a0) * scale;
    const double v = (a2 - 2.0 * a1 + a0) * scale;
    rr += r * r;
    vv += v * v;
  };
  for (Eigen::Index k = 0; k < k_; ++k) {
    add(t0.weights(k), t1.weights(k), t2.weights(k), 1.0);
    const auto& c0 = t0.covariances[static_cast<std::size_t>(k)];
    const auto& c1 = t1.covariances[static_cast<std::size_t>(k)];
    const auto& c2 = t2.covariances[static_cast<std::size_t>(k)];
    for (Eigen::Index i = 0; i < d_; ++i) {
      add(t0.means(i, k), t1.means(i, k), t2.means(i, k), inverse_scale_(i));
      for (Eigen::Index j = 0; j <= i; ++j) {
        add(c0(i, j), c1(i, j), c2(i, j), inverse_scale_(i) * inverse_scale_(j));
      }
    }
  }
  if (!(vv > 0.0)) return;  // EM stood still or moved along a line: nothing to extrapolate
  double alpha = -std::sqrt(rr / vv);
  if (!(alpha < -1.0)) return;  // the step would not go beyond θ2

  saved_ = mixture_;
  int cuts = 0;
  int evaluations = 0;
  while (alpha < -1.0) {
    if (!BuildExtrapolation(alpha, outcome)) {
      if (++cuts > kMaxStepCuts) break;
      alpha = 0.5 * (alpha - 1.0);
      continue;
    }
    resp_.swap(resp_trial_);
    const double candidate = EStep(outcome.iterations + 1, /*strict=*/false);
    // NaN (a non-finite log-likelihood) fails the test too.
    if (candidate >= outcome.trace.back()) {
      outcome.trace.push_back(candidate);
      ++outcome.iterations;
      ++outcome.extrapolations;
      outcome.undo_pending = true;
      outcome.finished = outcome.iterations >= options_.max_iter;
      return;
    }
    resp_.swap(resp_trial_);
    ++outcome.extrapolations_rejected;
    if (++evaluations >= kMaxEvaluations) break;
    alpha = 0.5 * (alpha - 1.0);
  }
  mixture_ = saved_;
}

bool EmRun::BuildExtrapolation(double alpha, RunOutcome& outcome) {
  const Mixture& t0 = cycle_start_;
  const Mixture& t1 = cycle_middle_;
  const Mixture& t2 = saved_;
  const double c1 = -2.0 * alpha;
  const double c2 = alpha * alpha;
  const auto step = [c1, c2](double a0, double a1, double a2) {
    return a0 + c1 * (a1 - a0) + c2 * (a2 - 2.0 * a1 + a0);
  };
  double total = 0.0;
  for (Eigen::Index k = 0; k < k_; ++k) {
    const double w = step(t0.weights(k), t1.weights(k), t2.weights(k));
    if (!(w > 0.0)) {
      ++outcome.step_cuts_weights;
      return false;
    }
    mixture_.weights(k) = w;
    total += w;
  }
  mixture_.weights /= total;
  for (Eigen::Index k = 0; k < k_; ++k) {
    const auto& c0 = t0.covariances[static_cast<std::size_t>(k)];
    const auto& cm = t1.covariances[static_cast<std::size_t>(k)];
    const auto& ce = t2.covariances[static_cast<std::size_t>(k)];
    Eigen::MatrixXd& sigma = mixture_.covariances[static_cast<std::size_t>(k)];
    for (Eigen::Index i = 0; i < d_; ++i) {
      mixture_.means(i, k) = step(t0.means(i, k), t1.means(i, k), t2.means(i, k));
      for (Eigen::Index j = 0; j <= i; ++j) {
        const double value = step(c0(i, j), cm(i, j), ce(i, j));
        sigma(i, j) = value;
        sigma(j, i) = value;
      }
    }
    shifted_ = sigma;
    shifted_.diagonal().array() -= options_.reg_covar;
    llt_.compute(shifted_);
    bool ok = llt_.info() == Eigen::Success;
    for (Eigen::Index i = 0; ok && i < d_; ++i) ok = llt_.matrixLLT()(i, i) > 0.0;
    if (!ok) {
      ++outcome.step_cuts_covariance;
      return false;
    }
  }
  if (FactoriseAll() >= 0) {
    ++outcome.step_cuts_covariance;
    return false;
  }
  return true;
}

}  // namespace boptgmm::em_internal
