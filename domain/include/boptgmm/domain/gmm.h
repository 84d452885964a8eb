#pragma once
/// @file
/// The Gaussian mixture model value type over the joint [s, ṡ].

#include <string>
#include <vector>

#include <Eigen/Core>

namespace boptgmm {

/// What a Gmm's covariances must satisfy.
enum class CovarianceRequirement {
  /// Every joint covariance is symmetric positive definite: the model is a
  /// proper density (what EM produces).
  kJointPositiveDefinite,
  /// Every joint covariance is symmetric and its position block Σ_s is
  /// positive definite: enough for GMR, which only reads Σ_s and Σ_ṡs. Updates
  /// of the cross block (the reference implementation's choice) can make the
  /// joint matrix indefinite while the policy stays well defined.
  kRegression,
};

/// A K-component Gaussian mixture over the joint vector [s, ṡ] of dimension
/// 2·state_dim, where s is the state (end-effector position in the object
/// frame, metres) and ṡ its velocity (m/s). Components are ordered; component
/// k has weight weights()(k), mean means()[k] and covariance covariances()[k].
///
/// Immutable once built, copyable and movable. The constructor validates and
/// throws InvalidArgument naming the component and value at fault.
class Gmm {
 public:
  /// Builds and validates a mixture.
  /// @param weights      K mixture weights, each in [0, 1], summing to 1 within 1e-9.
  /// @param means        K vectors of length 2·state_dim.
  /// @param covariances  K symmetric matrices (2·state_dim)², symmetric to a
  ///                     relative 1e-9; stored exactly symmetric.
  /// @param state_dim    |S| >= 1.
  /// @param requirement  which positive-definiteness to demand (see enum).
  /// @throws InvalidArgument on any violation, naming component k and the value.
  Gmm(Eigen::VectorXd weights, std::vector<Eigen::VectorXd> means,
      std::vector<Eigen::MatrixXd> covariances, int state_dim,
      CovarianceRequirement requirement =
          CovarianceRequirement::kJointPositiveDefinite);

  /// Number of components K.
  int num_components() const { return static_cast<int>(means_.size()); }
  /// |S|, the dimension of the state s.
  int state_dim() const { return state_dim_; }
  /// 2·|S|, the dimension of [s, ṡ].
  int joint_dim() const { return 2 * state_dim_; }

  const Eigen::VectorXd& weights() const { return weights_; }
  const std::vector<Eigen::VectorXd>& means() const { return means_; }
  const std::vector<Eigen::MatrixXd>& covariances() const { return covariances_; }

  /// μ_s,k: the state part of component k's mean.
  Eigen::VectorXd StateMean(int k) const;
  /// μ_ṡ,k: the velocity part of component k's mean.
  Eigen::VectorXd VelocityMean(int k) const;
  /// Σ_s,k: the state block.
  Eigen::MatrixXd StateCovariance(int k) const;
  /// Σ_ṡs,k: the velocity–state cross block (rows ṡ, columns s).
  Eigen::MatrixXd CrossCovariance(int k) const;
  /// Σ_ṡ,k: the velocity block.
  Eigen::MatrixXd VelocityCovariance(int k) const;

  /// True when every joint covariance is positive definite (always true when
  /// the model was built with kJointPositiveDefinite).
  bool joint_positive_definite() const { return joint_positive_definite_; }

  /// log p(x) of the mixture at a joint point x (length joint_dim), computed
  /// with Cholesky factors and log-sum-exp.
  /// @throws InvalidArgument when x has the wrong size or a non-finite entry,
  ///         or when the model is not a proper density (!joint_positive_definite()).
  double LogDensity(const Eigen::Ref<const Eigen::VectorXd>& x) const;

 private:
  Eigen::VectorXd weights_;
  std::vector<Eigen::VectorXd> means_;
  std::vector<Eigen::MatrixXd> covariances_;
  int state_dim_ = 0;
  bool joint_positive_definite_ = false;
};

/// Exact equality of every weight, mean and covariance entry (for
/// reproducibility tests and resume checks).
bool operator==(const Gmm& a, const Gmm& b);

}  // namespace boptgmm
