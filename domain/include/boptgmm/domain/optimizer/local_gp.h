#pragma once
/// @file
/// A small Gaussian process for trust-region proposals.
///
/// A random forest predicts piecewise-constant values, so inside a small trust
/// region every candidate often scores the same and the proposal is a random
/// point. A GP on the points nearest the region's centre interpolates, which
/// is what exploiting a good point needs (TuRBO uses a GP the same way).
/// Isotropic Matérn-5/2 kernel on unit-cube coordinates; the lengthscale and
/// the noise come from a grid by maximum marginal likelihood.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "boptgmm/domain/optimizer/acquisition.h"
#include "boptgmm/domain/optimizer/acquisition_maximizer.h"

namespace boptgmm {

/// Settings of the local GP.
struct LocalGpOptions {
  /// The GP learns from at most this many trials nearest the centre.
  int max_points = 100;
  /// Lengthscale candidates, in units of √D (unit-cube distance).
  std::vector<double> lengthscales = {0.03, 0.06, 0.12, 0.25, 0.5, 1.0};
  /// Noise-variance candidates, relative to the standardised targets' variance 1.
  std::vector<double> noise_variances = {1e-6, 1e-2, 0.1};

  bool IsValid(std::string* error) const;
};

/// A fitted GP: posterior mean and standard deviation of the targets.
/// Immutable, copyable.
class LocalGp {
 public:
  /// Fits to the rows of x (n × D, unit cube) and targets y (n ≥ 1).
  /// @throws InvalidArgument for mismatched sizes, n = 0, non-finite values or
  ///         invalid options; NumericalError if no grid point gives a
  ///         positive-definite kernel matrix.
  static LocalGp Fit(const Eigen::MatrixXd& x, const Eigen::VectorXd& y,
                     const LocalGpOptions& options);

  /// Posterior mean and standard deviation (of the latent function, in the
  /// targets' units) at every row of `points`.
  void Predict(const Eigen::MatrixXd& points, Eigen::VectorXd* mean,
               Eigen::VectorXd* stddev) const;

  /// The chosen lengthscale (unit-cube distance) and noise variance (relative).
  double lengthscale() const { return lengthscale_; }
  double noise_variance() const { return noise_variance_; }
  /// Lowest posterior mean over the training points (η for EI).
  double best_mean() const { return best_mean_; }

 private:
  Eigen::MatrixXd x_;          // training points as columns (D × n)
  Eigen::MatrixXd cholesky_;   // lower factor of K + noise·I
  Eigen::VectorXd alpha_;      // (K + noise·I)⁻¹ (y − offset) / scale
  double offset_ = 0.0;
  double scale_ = 1.0;
  double lengthscale_ = 1.0;
  double noise_variance_ = 0.0;
  double best_mean_ = 0.0;
};

/// The acquisition of a LocalGp: AcquisitionScore(kind, η, μ, σ) with η the
/// GP's best_mean(). Holds a reference: the GP must outlive it.
class GpAcquisition final : public AcquisitionSurface {
 public:
  GpAcquisition(const LocalGp& gp, AcquisitionKind kind) : gp_(gp), kind_(kind) {}
  void Score(const Eigen::MatrixXd& points, Eigen::VectorXd* scores) const override;

 private:
  const LocalGp& gp_;
  AcquisitionKind kind_;
};

}  // namespace boptgmm
