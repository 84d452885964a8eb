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

/// How FitGmm moves between EM iterates.
enum class EmAcceleration {
  /// Plain EM: every step is one E-step and one M-step.
  kNone,
  /// SQUAREM (Varadhan & Roland 2008, scheme S3): after two EM steps the
  /// parameters are extrapolated along the observed direction; the
  /// extrapolation is kept only when it is a valid mixture (weights in the
  /// simplex, every Σ − reg_covar·I positive definite; the step is shortened
  /// up to three times otherwise) and does not lower the log-likelihood
  /// below the second EM step's, else EM continues from that step. The
  /// log-likelihood trace therefore rises as under plain EM. When
  /// reg_covar > 0 and the EM step after a kept extrapolation lowers the
  /// log-likelihood (the regularised M-step does not maximise it), the
  /// extrapolation is undone; after two undos the run goes on as plain EM.
  kSquarem,
};

/// Which compilation of EM's inner loops runs. All give bit-identical results
/// (same IEEE operations in the same order, no FMA); they differ in speed.
enum class EmKernels {
  /// The widest the CPU supports: AVX-512, AVX2, else baseline x86-64 (SSE2).
  kAuto,
  /// Baseline x86-64 (SSE2) whatever the CPU.
  kBaseline,
  /// AVX2 when the CPU has it, else baseline.
  kAvx2,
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
  /// Plain EM by default. kSquarem needs fewer E-steps (bench data, K = 5:
  /// 36 iterations of which 11 extrapolations, against 41 EM steps) and
  /// there ended higher from each of 300 starts tried, but an extrapolation
  /// can carry the fit into another basin: on one test data set (8-D, K = 6)
  /// it ended 0.026 lower. Opt in where the speed matters more.
  EmAcceleration acceleration = EmAcceleration::kNone;
  /// Which compilation of the inner loops runs (results are the same).
  EmKernels kernels = EmKernels::kAuto;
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
  /// Whether the best initialisation met `tol` within `max_iter` iterations:
  /// an EM step changed the mean log-likelihood by less than `tol`. Under
  /// kSquarem, once an extrapolation has been kept, the change tested is
  /// that of a whole cycle (two EM steps and the extrapolation): a single
  /// EM step right after a long extrapolation can change little far from
  /// convergence. As in scikit-learn, which tests the change one iteration
  /// late, one more EM step follows the one that met `tol` (unless max_iter
  /// is reached).
  bool converged = false;
  /// Parameter updates after the M-step from the k-means labels, run by the
  /// best initialisation, at most max_iter: EM steps plus accepted
  /// extrapolations (the latter counted in `extrapolations`).
  int iterations = 0;
  /// EmAcceleration::kSquarem only, for the best initialisation: extrapolations
  /// kept (each also counts as an iteration).
  int extrapolations = 0;
  /// ... extrapolations evaluated but dropped because the log-likelihood fell
  /// below the preceding EM step's (EM went on from that step).
  int extrapolations_rejected = 0;
  /// ... times an extrapolated step was shortened because some Σ − reg_covar·I
  /// was not positive definite (a shortened step is then checked again).
  int step_cuts_covariance = 0;
  /// ... times an extrapolated step was shortened because a weight left the simplex.
  int step_cuts_weights = 0;
  /// Restarts whose k-means labels and centres were new; a restart repeating
  /// an earlier one's k-means result exactly would repeat its EM run exactly
  /// (and lose the tie), so it is not run again. Counted over all restarts.
  int distinct_initialisations = 0;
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
  /// from the k-means labels, entry i after iteration i (an EM step or an
  /// accepted extrapolation; so iterations + 1 entries; the last equals
  /// mean_log_likelihood).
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
/// scikit-learn does); clusters are numbered by their lowest sample index, so
/// restarts that reach the same k-means partition start identically and run
/// EM once. Initialisation r draws from its own engine seeded with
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
