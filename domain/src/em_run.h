#pragma once
// Private to FitGmm: one EM run from one k-means start (em_run.cc), its
// SQUAREM acceleration (squarem.cc) and the state a paused run keeps between
// the burn-in and the rest of a race (racing.cc).

#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "boptgmm/domain/em.h"
#include "boptgmm/domain/random.h"
#include "em_kernels.h"
#include "kmeans.h"

namespace boptgmm::em_internal {

// SQUAREM: kept extrapolations that may be undone per run before it goes on
// as plain EM (bounds the work undos waste; see EmRun::CheckLastExtrapolation).
constexpr int kMaxUndone = 2;

// Parameters of one EM run and the factors its E-step needs.
struct Mixture {
  Eigen::VectorXd weights;                   // K
  Eigen::MatrixXd means;                     // D×K, one column per component
  std::vector<Eigen::MatrixXd> covariances;  // K of D×D, exactly symmetric
  std::vector<Eigen::MatrixXd> factors;      // lower Cholesky factors of covariances
  Eigen::MatrixXd inverse_pivots;            // D×K, 1 / L_ii
  Eigen::VectorXd log_norms;                 // K, log w_k − ½(D log 2π + log det Σ_k)
};

// State of one initialisation: paused after some iterations (racing) or finished.
struct RunOutcome {
  int restart = 0;
  Mixture mixture;
  Eigen::MatrixXd resp;  // responsibilities of the last E-step; kept only while paused
  // SQUAREM cycle position (EM steps done since the cycle began: 0, 1, 2)
  // and the iterates it began with; kept only while paused.
  int phase = 0;
  int cycle_start_entry = 0;  // trace index of θ0
  Mixture cycle_start;
  Mixture cycle_middle;
  bool converged = false;  // tol met (one more iteration follows, as in scikit-learn)
  bool finished = false;
  int iterations = 0;
  int extrapolations = 0;
  int extrapolations_rejected = 0;
  int step_cuts_covariance = 0;
  int step_cuts_weights = 0;
  int undone = 0;             // kept extrapolations undone (see CheckLastExtrapolation)
  bool undo_pending = false;  // an extrapolation was kept and no EM step has followed yet
  Mixture undo_mixture;       // θ2 and its responsibilities while paused with undo_pending
  Eigen::MatrixXd undo_resp;
  std::vector<double> trace;  // empty: not run (a repeated start) or eliminated by racing
};

// One EM fit from one k-means++ start. Holds every buffer, sized once, so the
// iterations allocate nothing and restarts reuse the memory.
//
// The working copy of the samples keeps the caller's N×D column-major layout
// (padded to whole tiles): each coordinate is a contiguous run over samples,
// so the kernels vectorise across samples. A D×N copy would put the short
// loop over D innermost, where 6 doubles fill only three SSE2 packets.
class EmRun {
 public:
  // Prepares a fit of `samples` (N×D, checked by the caller) with `options`;
  // both must outlive the run.
  EmRun(const Eigen::MatrixXd& samples, const EmOptions& options);
  EmRun(const EmRun&) = delete;
  EmRun& operator=(const EmRun&) = delete;

  // k-means++ seeds and Lloyd refinement for one restart (see KMeans::Run).
  void Initialise(RandomEngine& rng);

  // The k-means result of the last Initialise: the whole input of EM's start.
  const std::vector<Eigen::Index>& labels() const { return kmeans_.labels(); }
  const Eigen::MatrixXd& centres() const { return kmeans_.centres(); }

  // EM of `restart` from the last Initialise, up to iteration `limit` (or convergence).
  RunOutcome Start(int restart, int limit);

  // Resumes a paused initialisation up to iteration `limit`. The mixture and
  // responsibilities are the whole state carried between iterations, so a
  // resumed run is bit-identical to an uninterrupted one.
  void Resume(RunOutcome& outcome, int limit);

 private:
  // Iterates (EM steps and SQUAREM cycles) until finished or `limit`.
  void Advance(RunOutcome& outcome, int limit);

  // One EM iteration from resp_. scikit-learn tests the change one iteration
  // late, so the step that meets tol is followed by one more; doing the same
  // keeps the result at least as good as scikit-learn's for the same start.
  // test_tol = false leaves the tol test to the caller (SQUAREM cycles).
  void EmStep(RunOutcome& outcome, bool test_tol);

  // Responsibilities into resp_ (overwriting the log densities in place);
  // returns the mean log-likelihood of the current mixture.
  // strict = false returns a non-finite value instead of throwing (for
  // extrapolated candidates, which are then rejected).
  double EStep(int iteration, bool strict);

  // Weights, means and covariances from resp_. A component with no
  // responsibility mass at all (zero or subnormal) keeps its mean and
  // covariance: still a generalised EM step (the likelihood cannot drop),
  // unlike re-seeding, and it avoids scikit-learn's drift of such a mean to 0.
  void MStep();

  // Cholesky factors and log normalisers of every component.
  // @throws NumericalError when a covariance is not numerically positive definite.
  void Factorise(int iteration);

  // As Factorise; returns the first component whose covariance is not
  // numerically positive definite, or −1.
  Eigen::Index FactoriseAll();

  // Throws the NumericalError naming component k.
  [[noreturn]] void FailCollapsed(Eigen::Index k, int iteration) const;

  // SQUAREM (squarem.cc).
  // With reg_covar > 0 the log-likelihood is not what the regularised
  // M-step increases: an extrapolated point can score above the EM path and
  // the EM step from it then fall. If the EM step right after a kept
  // extrapolation lowers the log-likelihood, the extrapolation is undone
  // (back to the plain EM point θ2 it started from, whose state is still in
  // saved_ and resp_trial_) and EM goes on from there; after kMaxUndone
  // undos the run continues as plain EM. So no fall follows an extrapolation.
  void CheckLastExtrapolation(RunOutcome& outcome);

  // SQUAREM's S3 step from θ0 = cycle_start_, θ1 = cycle_middle_ and the
  // current θ2 (whose E-step is in resp_): r = θ1 − θ0, v = θ2 − 2θ1 + θ0,
  // α = −‖r‖/‖v‖, θ' = θ0 − 2αr + α²v (α = −1 gives θ2). θ' is kept, as an
  // iteration, only if it is a valid mixture and its log-likelihood is at
  // least θ2's; otherwise θ2 and its responsibilities stay. Either way the
  // trace never falls.
  void Extrapolate(RunOutcome& outcome);

  // θ' for step length α into mixture_ (θ2 is in saved_), factorised; false
  // (counting the reason) when a weight is not positive or some
  // Σ − reg_covar·I is not positive definite: EM never produces such a
  // mixture, and the next M-step would undo a covariance shrunk below the
  // regularisation, lowering the log-likelihood.
  bool BuildExtrapolation(double alpha, RunOutcome& outcome);

  const Eigen::MatrixXd& x_;
  const EmOptions& options_;
  const Eigen::Index n_;
  const Eigen::Index n_padded_;
  const Eigen::Index d_;
  const Eigen::Index k_;
  int restart_ = 0;

  const KernelTable kernels_;
  TileScratch scratch_;

  Mixture mixture_;
  const double* x_data_ = nullptr;  // n_padded × D: the samples, or x_padded_
  Eigen::MatrixXd x_padded_;        // padded copy when N is not a whole number of tiles
  Eigen::MatrixXd resp_;        // n_padded × K: log densities, then responsibilities
  Eigen::MatrixXd resp_trial_;  // the other buffer, for an extrapolated candidate's E-step
  // SQUAREM: the cycle's first two iterates and the plain EM point, and the
  // per-coordinate inverse scales its step length is measured in.
  Mixture cycle_start_;
  Mixture cycle_middle_;
  Mixture saved_;
  Eigen::VectorXd inverse_scale_;
  Eigen::MatrixXd shifted_;  // Σ − reg_covar·I of a candidate
  Eigen::VectorXd row_max_;  // per sample: the largest log w_k N(x_n; k)
  Eigen::VectorXd row_sum_;  // per sample: Σ_k exp(·), then its inverse
  Eigen::Index log_block_;          // samples per product in EStep's log sum
  Eigen::VectorXd block_products_;  // one product of row sums per block
  Eigen::VectorXd mass_;         // K: Σ_n r_nk
  Eigen::VectorXd log_weights_;  // K
  Eigen::VectorXd pivot_floor_;
  KMeans kmeans_;
  // M-step moments of one component.
  Eigen::VectorXd first_;
  Eigen::VectorXd second_;
  Eigen::VectorXd reference_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
};

}  // namespace boptgmm::em_internal
