#include "boptgmm/domain/gmm.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <utility>

#include <Eigen/Cholesky>

#include "boptgmm/domain/errors.h"

namespace boptgmm {
namespace {

constexpr double kWeightSumTolerance = 1e-9;
constexpr double kSymmetryTolerance = 1e-9;
constexpr double kLogTwoPi = 1.8378770664093454835606594728112;

[[noreturn]] void Fail(const std::string& what) {
  throw InvalidArgument("Gmm: " + what);
}

std::string Describe(const Eigen::MatrixXd& m) {
  std::ostringstream out;
  out.precision(17);
  out << "[";
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    out << (r ? "; " : "");
    for (Eigen::Index c = 0; c < m.cols(); ++c) out << (c ? ", " : "") << m(r, c);
  }
  out << "]";
  return out.str();
}

bool IsPositiveDefinite(const Eigen::MatrixXd& m) {
  Eigen::LLT<Eigen::MatrixXd> llt(m);
  return llt.info() == Eigen::Success;
}

}  // namespace

Gmm::Gmm(Eigen::VectorXd weights, std::vector<Eigen::VectorXd> means,
         std::vector<Eigen::MatrixXd> covariances, int state_dim,
         CovarianceRequirement requirement)
    : weights_(std::move(weights)),
      means_(std::move(means)),
      covariances_(std::move(covariances)),
      state_dim_(state_dim) {
  // Shapes.
  if (state_dim_ < 1) Fail("state_dim must be >= 1, got " + std::to_string(state_dim_));
  const Eigen::Index k_count = weights_.size();
  if (k_count < 1) Fail("needs at least one component, got 0 weights");
  if (static_cast<Eigen::Index>(means_.size()) != k_count ||
      static_cast<Eigen::Index>(covariances_.size()) != k_count) {
    Fail("got " + std::to_string(k_count) + " weights, " + std::to_string(means_.size()) +
         " means and " + std::to_string(covariances_.size()) + " covariances");
  }
  const int d = joint_dim();

  // Weights form a distribution.
  double sum = 0.0;
  for (Eigen::Index k = 0; k < k_count; ++k) {
    const double w = weights_(k);
    if (!std::isfinite(w) || w < 0.0 || w > 1.0) {
      std::ostringstream out;
      out.precision(17);
      out << "weight of component " << k << " is " << w << ", outside [0, 1]";
      Fail(out.str());
    }
    sum += w;
  }
  if (std::abs(sum - 1.0) > kWeightSumTolerance) {
    std::ostringstream out;
    out.precision(17);
    out << "weights sum to " << sum << ", not 1";
    Fail(out.str());
  }

  joint_positive_definite_ = true;
  for (Eigen::Index k = 0; k < k_count; ++k) {
    const std::string name = "component " + std::to_string(k);
    Eigen::VectorXd& mu = means_[k];
    Eigen::MatrixXd& sigma = covariances_[k];
    if (mu.size() != d) {
      Fail(name + " mean has length " + std::to_string(mu.size()) + ", expected " +
           std::to_string(d) + " (2 x state_dim " + std::to_string(state_dim_) + ")");
    }
    if (sigma.rows() != d || sigma.cols() != d) {
      Fail(name + " covariance is " + std::to_string(sigma.rows()) + "x" +
           std::to_string(sigma.cols()) + ", expected " + std::to_string(d) + "x" +
           std::to_string(d));
    }
    for (int i = 0; i < d; ++i) {
      if (!std::isfinite(mu(i))) {
        Fail(name + " mean entry " + std::to_string(i) + " is not finite");
      }
      for (int j = 0; j < d; ++j) {
        if (!std::isfinite(sigma(i, j))) {
          Fail(name + " covariance entry (" + std::to_string(i) + ", " + std::to_string(j) +
               ") is not finite");
        }
      }
    }
    // Symmetric to a relative tolerance, then made exactly symmetric so that
    // later factorisations see the same matrix bit for bit.
    const double scale = std::max(sigma.cwiseAbs().maxCoeff(), std::numeric_limits<double>::min());
    const double asymmetry = (sigma - sigma.transpose()).cwiseAbs().maxCoeff();
    if (asymmetry > kSymmetryTolerance * scale) {
      std::ostringstream out;
      out.precision(17);
      out << name << " covariance is not symmetric (largest |S - S^T| = " << asymmetry
          << "): " << Describe(sigma);
      Fail(out.str());
    }
    sigma = (0.5 * (sigma + sigma.transpose())).eval();

    if (!IsPositiveDefinite(sigma.topLeftCorner(state_dim_, state_dim_))) {
      Fail(name + " state covariance block is not positive definite: " +
           Describe(sigma.topLeftCorner(state_dim_, state_dim_)));
    }
    const bool joint_pd = IsPositiveDefinite(sigma);
    if (!joint_pd && requirement == CovarianceRequirement::kJointPositiveDefinite) {
      Fail(name + " covariance is not positive definite: " + Describe(sigma));
    }
    joint_positive_definite_ = joint_positive_definite_ && joint_pd;
  }
}

Eigen::VectorXd Gmm::StateMean(int k) const { return means_.at(k).head(state_dim_); }
Eigen::VectorXd Gmm::VelocityMean(int k) const { return means_.at(k).tail(state_dim_); }
Eigen::MatrixXd Gmm::StateCovariance(int k) const {
  return covariances_.at(k).topLeftCorner(state_dim_, state_dim_);
}
Eigen::MatrixXd Gmm::CrossCovariance(int k) const {
  return covariances_.at(k).bottomLeftCorner(state_dim_, state_dim_);
}
Eigen::MatrixXd Gmm::VelocityCovariance(int k) const {
  return covariances_.at(k).bottomRightCorner(state_dim_, state_dim_);
}

double Gmm::LogDensity(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  if (x.size() != joint_dim()) {
    throw InvalidArgument("Gmm::LogDensity: point has length " + std::to_string(x.size()) +
                          ", expected " + std::to_string(joint_dim()));
  }
  if (!x.allFinite()) throw InvalidArgument("Gmm::LogDensity: point has a non-finite entry");
  if (!joint_positive_definite_) {
    throw InvalidArgument(
        "Gmm::LogDensity: the model is not a density (a joint covariance is indefinite)");
  }
  // log Σ_k w_k N(x; μ_k, Σ_k) by log-sum-exp over components.
  const int d = joint_dim();
  double max_term = -std::numeric_limits<double>::infinity();
  Eigen::VectorXd terms(num_components());
  for (int k = 0; k < num_components(); ++k) {
    const Eigen::LLT<Eigen::MatrixXd> llt(covariances_[k]);
    const Eigen::VectorXd z = llt.matrixL().solve(x - means_[k]);
    const double log_det = 2.0 * llt.matrixLLT().diagonal().array().log().sum();
    terms(k) = std::log(weights_(k)) - 0.5 * (d * kLogTwoPi + log_det + z.squaredNorm());
    max_term = std::max(max_term, terms(k));
  }
  if (!std::isfinite(max_term)) return max_term;
  return max_term + std::log((terms.array() - max_term).exp().sum());
}

bool operator==(const Gmm& a, const Gmm& b) {
  if (a.state_dim() != b.state_dim() || a.num_components() != b.num_components()) return false;
  if (a.weights() != b.weights()) return false;
  for (int k = 0; k < a.num_components(); ++k) {
    if (a.means()[k] != b.means()[k] || a.covariances()[k] != b.covariances()[k]) return false;
  }
  return true;
}

}  // namespace boptgmm
