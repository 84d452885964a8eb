#include "boptgmm/domain/optimizer/local_gp.h"

#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Cholesky>

#include "boptgmm/domain/errors.h"

namespace boptgmm {
namespace {

constexpr double kSqrt5 = 2.23606797749978969641;
// Added to every diagonal so that a noise-free grid point still factors.
constexpr double kJitter = 1e-8;

double Matern52(double distance, double lengthscale) {
  const double r = kSqrt5 * distance / lengthscale;
  return (1.0 + r + r * r / 3.0) * std::exp(-r);
}

// Euclidean distances between the columns of a (D × m) and b (D × n), via
// ‖a‖² + ‖b‖² − 2aᵀb so that the bulk of the work is one matrix product.
Eigen::MatrixXd Distances(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  Eigen::MatrixXd d = -2.0 * (a.transpose() * b);
  d.colwise() += a.colwise().squaredNorm().transpose();
  d.rowwise() += b.colwise().squaredNorm();
  return d.cwiseMax(0.0).cwiseSqrt();
}

}  // namespace

bool LocalGpOptions::IsValid(std::string* error) const {
  std::ostringstream message;
  if (max_points < 1) message << "max_points " << max_points << " < 1; ";
  if (lengthscales.empty()) message << "no lengthscale candidates; ";
  for (const double l : lengthscales) {
    if (!(l > 0.0 && std::isfinite(l))) message << "lengthscale " << l << " is not positive; ";
  }
  if (noise_variances.empty()) message << "no noise candidates; ";
  for (const double n : noise_variances) {
    if (!(n >= 0.0 && std::isfinite(n))) message << "noise variance " << n << " is negative; ";
  }
  const std::string text = message.str();
  if (error != nullptr) *error = text;
  return text.empty();
}

LocalGp LocalGp::Fit(const Eigen::MatrixXd& x, const Eigen::VectorXd& y,
                     const LocalGpOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw InvalidArgument("LocalGpOptions: " + error);
  if (x.rows() == 0 || x.rows() != y.size()) {
    std::ostringstream message;
    message << "LocalGp::Fit: " << x.rows() << " points and " << y.size()
            << " targets (need the same number, at least 1)";
    throw InvalidArgument(message.str());
  }
  if (!x.allFinite() || !y.allFinite()) {
    throw InvalidArgument("LocalGp::Fit: points or targets are not finite");
  }
  const Eigen::Index n = x.rows();
  LocalGp gp;
  gp.x_ = x.transpose();
  gp.offset_ = y.mean();
  const double variance = (y.array() - gp.offset_).square().mean();
  gp.scale_ = variance > 0.0 ? std::sqrt(variance) : 1.0;
  const Eigen::VectorXd standardised = (y.array() - gp.offset_) / gp.scale_;
  const Eigen::MatrixXd distances = Distances(gp.x_, gp.x_);
  const double root_dims = std::sqrt(static_cast<double>(x.cols()));

  double best_evidence = -std::numeric_limits<double>::infinity();
  Eigen::MatrixXd kernel(n, n);
  for (const double relative_lengthscale : options.lengthscales) {
    const double lengthscale = relative_lengthscale * root_dims;
    for (Eigen::Index j = 0; j < n; ++j) {
      for (Eigen::Index i = 0; i < n; ++i) kernel(i, j) = Matern52(distances(i, j), lengthscale);
    }
    for (const double noise : options.noise_variances) {
      Eigen::MatrixXd noisy = kernel;
      noisy.diagonal().array() += noise + kJitter;
      const Eigen::LLT<Eigen::MatrixXd> llt(noisy);
      if (llt.info() != Eigen::Success) continue;
      const Eigen::VectorXd alpha = llt.solve(standardised);
      const Eigen::MatrixXd lower = llt.matrixL();
      // log p(y) = −½ yᵀα − Σ log L_ii − n/2 log 2π (the constant is dropped).
      const double evidence =
          -0.5 * standardised.dot(alpha) - lower.diagonal().array().log().sum();
      if (evidence > best_evidence) {
        best_evidence = evidence;
        gp.cholesky_ = lower;
        gp.alpha_ = alpha;
        gp.lengthscale_ = lengthscale;
        gp.noise_variance_ = noise;
      }
    }
  }
  if (!std::isfinite(best_evidence)) {
    throw NumericalError(
        "LocalGp::Fit: no lengthscale/noise candidate gave a positive-definite kernel matrix; "
        "add a larger noise candidate");
  }
  // η: the lowest posterior mean over the training points.
  Eigen::MatrixXd train_kernel(n, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index i = 0; i < n; ++i) {
      train_kernel(i, j) = Matern52(distances(i, j), gp.lengthscale_);
    }
  }
  gp.best_mean_ = gp.offset_ + gp.scale_ * (train_kernel * gp.alpha_).minCoeff();
  return gp;
}

void LocalGp::Predict(const Eigen::MatrixXd& points, Eigen::VectorXd* mean,
                      Eigen::VectorXd* stddev) const {
  if (points.cols() != x_.rows()) {
    std::ostringstream message;
    message << "LocalGp::Predict: points have " << points.cols() << " columns, the GP "
            << x_.rows();
    throw InvalidArgument(message.str());
  }
  // Cross-kernel stored n × M so that one triangular solve gives all variances.
  Eigen::MatrixXd cross = Distances(x_, points.transpose());
  cross = cross.unaryExpr([this](double d) { return Matern52(d, lengthscale_); });
  *mean = (offset_ + scale_ * (cross.transpose() * alpha_).array()).matrix();
  const Eigen::MatrixXd v = cholesky_.triangularView<Eigen::Lower>().solve(cross);
  const Eigen::VectorXd latent =
      (1.0 - v.colwise().squaredNorm().transpose().array()).max(1e-12).matrix();
  *stddev = (scale_ * latent.array().sqrt()).matrix();
}

void GpAcquisition::Score(const Eigen::MatrixXd& points, Eigen::VectorXd* scores) const {
  Eigen::VectorXd mean;
  Eigen::VectorXd stddev;
  gp_.Predict(points, &mean, &stddev);
  scores->resize(points.rows());
  const double eta = gp_.best_mean();
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    (*scores)[i] = AcquisitionScore(kind_, eta, mean[i], stddev[i]);
  }
}

}  // namespace boptgmm
