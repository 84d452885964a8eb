#pragma once
/// @file
/// Expectation–maximisation fitting of a full-covariance Gmm.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "boptgmm/domain/gmm.h"
#include "boptgmm/domain/random.h"

namespace boptgmm {

/// How FitGmm spends its work across n_init restarts.
enum class RestartSelection {
  /// Every restart runs EM to convergence; the best final log-likelihood
  /// wins (scikit-learn's behaviour).
  kExhaustive,
  /// Every restart runs `race_iterations` EM iterations; only the
  /// `race_survivors` best by log-likelihood at that point run on to
  /// convergence. Trades a small risk of dropping a restart that starts
  /// slowly but ends best for far less work when n_init is large.
  kRace,
};

/// Settings for FitGmm; defaults follow scikit-learn's GaussianMixture.
struct EmOptions {
  /// K, the number of components (>= 1).
  int num_components = 5;
  /// Iterations per initialisation (>= 1).
  int max_iter = 100;
  /// Convergence when the mean log-likelihood changes by less than this (> 0).
  double tol = 1e-3;
  /// Added to every covariance diagonal after each M-step (>= 0). The
  /// reference implementation used 1e-3.
  double reg_covar = 1e-6;
  /// Independent k-means++ initialisations; the best final log-likelihood wins.
  int n_init = 1;
  /// Run the k-means initialisation on per-column standardised data (zero
  /// mean, unit variance) instead of raw coordinates. Makes the start
  /// independent of units, which matters when columns differ in scale by
  /// orders of magnitude; EM itself is unaffected (it is affine invariant up
  /// to reg_covar). Off by default, as in scikit-learn: on demonstration data
  /// neither choice is better for every K.
  bool standardise_init = false;
  /// kRace: burn-in of all restarts, then only the leaders converge (see
  /// RestartSelection). Both choices give bit-identical results when
  /// n_init <= race_survivors. Exhaustive by default: on demonstration data
  /// the log-likelihood after a short burn-in does not predict the final one
  /// well (K = 7: the best optimum is reached late), so racing lost ~0.03 in
  /// median mean log-likelihood there, for 2–3× less time at n_init = 20.
  RestartSelection restart_selection = RestartSelection::kExhaustive;
  /// EM iterations every restart runs before the race is decided (>= 1).
  int race_iterations = 6;
  /// Restarts that run on to convergence after the burn-in (>= 1). A restart
  /// that already finished during the burn-in competes with its final value
  /// whatever its rank. Ties in rank keep the earlier restart.
  int race_survivors = 3;

  /// True when every field is in range; otherwise writes why into *error.
  bool IsValid(std::string* error) const;
};

/// How a fit went.
struct EmSummary {
  /// Whether the best initialisation met `tol` within `max_iter` iterations.
  /// As in scikit-learn, which tests the change one iteration late, one more
  /// iteration follows the one that met `tol` (unless max_iter is reached).
  bool converged = false;
  /// EM iterations (M-steps after the one from the k-means labels) run by
  /// the best initialisation, at most max_iter.
  int iterations = 0;
  /// Mean per-sample log-likelihood of the returned model.
  double mean_log_likelihood = 0.0;
  /// −2·N·mean_log_likelihood + p·ln N, p = K·d(d+1)/2 + K·d + K − 1.
  double bic = 0.0;
  /// −2·N·mean_log_likelihood + 2p.
  double aic = 0.0;
  /// Index of the initialisation that won (its seed is DeriveSeed(base, index)
  /// whatever the restart selection).
  int best_init = 0;
  /// Mean log-likelihood of the winning initialisation: entry 0 for the model
  /// from the k-means labels, entry i after EM iteration i (so
  /// iterations + 1 entries; the last equals mean_log_likelihood).
  /// Non-decreasing up to rounding when reg_covar = 0; with reg_covar
  /// comparable to a component's variance the regularised M-step is not an
  /// exact maximiser and the value may drift down by a tiny amount near
  /// convergence.
  std::vector<double> log_likelihood_trace;
  /// A human-readable multi-line report.
  std::string Report() const;
};

/// A fitted model and how the fit went.
struct EmResult {
  Gmm gmm;
  EmSummary summary;
};

/// Fits a K-component full-covariance Gmm to rows [s, ṡ] by EM, with
/// log-sum-exp responsibilities and Cholesky log densities.
///
/// Each initialisation runs greedy k-means++ seeding and Lloyd iterations
/// until no label changes, then starts EM from the hard k-means labels (as
/// scikit-learn does). Initialisation r draws from its own engine seeded with
/// DeriveSeed(base, r), where base is one draw from `rng`: FitGmm consumes
/// exactly one draw whatever n_init, and the result is bit-identical for a
/// given engine state. A component that loses all responsibility keeps its
/// previous mean and covariance (its weight becomes about 2e-15 / N), so empty
/// components never stop a fit.
/// @param samples    N × 2·state_dim, one sample per row, N >= K.
/// @param state_dim  |S|.
/// @throws InvalidArgument for invalid options, wrong shapes or non-finite data.
/// @throws NumericalError when a covariance is not positive definite after
///         adding reg_covar (degenerate data: repeated or collinear samples,
///         or K too large for them); the message names the component, the
///         iteration and the initialisation and says to raise reg_covar or
///         lower K.
EmResult FitGmm(const Eigen::MatrixXd& samples, int state_dim, const EmOptions& options,
                RandomEngine& rng);

}  // namespace boptgmm
