#pragma once
/// @file
/// Gaussian mixture regression ṡ = f(s): the policy executed on the robot.

#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "boptgmm/domain/gmm.h"

namespace boptgmm {

/// Scratch memory for GmrPolicy::Evaluate, made once by MakeWorkspace() so
/// evaluation allocates nothing. One per thread; not shared. Movable, not
/// copyable; a default-constructed or moved-from workspace holds nothing and
/// Evaluate refuses it with kInvalidInput.
class GmrWorkspace {
 public:
  GmrWorkspace();
  ~GmrWorkspace();
  GmrWorkspace(GmrWorkspace&&) noexcept;
  GmrWorkspace& operator=(GmrWorkspace&&) noexcept;
  GmrWorkspace(const GmrWorkspace&) = delete;
  GmrWorkspace& operator=(const GmrWorkspace&) = delete;

 private:
  friend class GmrPolicy;
  struct Buffers;
  std::unique_ptr<Buffers> buffers_;
};

/// Which evaluation kernel a GmrPolicy uses.
enum class GmrEvaluationPath {
  /// The fixed-size kernel (Eigen 3×3 / 3-vectors, contiguous per-component
  /// storage) when |S| = 3, the general dynamic-size kernel otherwise.
  kAutomatic,
  /// Always the general kernel: for tests and benchmarks that compare the two.
  kGeneral,
};

/// What happened during one evaluation.
enum class GmrStatus {
  /// Normal: responsibilities from the densities.
  kOk,
  /// Every Mahalanobis distance overflowed double range (|s − μ| ≳ 1e154 σ),
  /// so even the log-domain terms were −inf; the nearest component, found
  /// from rescaled distances, was followed. Only for extreme inputs.
  kNearestComponentFallback,
  /// The input had a non-finite entry (or wrong size); the output is zeros.
  kInvalidInput,
};

/// Optional outputs of one evaluation. Each non-null pointer must point to an
/// object of the right size: responsibilities K, conditional covariance and
/// Jacobian |S|×|S|. Pre-size them; Evaluate never resizes (a wrong size gives
/// kInvalidInput). They must not alias each other or the input.
struct GmrOutputs {
  /// h_k(s) for every component k of the Gmm (0 for weight-0 components).
  Eigen::VectorXd* responsibilities = nullptr;
  /// Cov[ṡ | s] = Σ_k h_k (Σ_ṡ|s,k + m_k m_kᵀ) − ṁ ṁᵀ (law of total covariance),
  /// with m_k = A_k s + b_k and Σ_ṡ|s,k = Σ_ṡ,k − A_k Σ_sṡ,k. Evaluated in the
  /// equivalent form Σ_k h_k (Σ_ṡ|s,k + (m_k − ṁ)(m_k − ṁ)ᵀ), which does not
  /// cancel catastrophically. (m²/s²). Can be indefinite for a
  /// CovarianceRequirement::kRegression model whose joint matrix is indefinite.
  Eigen::MatrixXd* conditional_covariance = nullptr;
  /// ∂ṡ/∂s at s (1/s): Σ_k h_k A_k + Σ_k h_k (m_k − ṁ)(∂ log ρ_k/∂s)ᵀ with
  /// ρ_k = π_k N(s; μ_s,k, Σ_s,k) and ∂ log ρ_k/∂s = −Σ_s,k⁻¹ (s − μ_s,k).
  Eigen::MatrixXd* jacobian = nullptr;
};

/// A GMR policy compiled once from a Gmm: per component the regression
/// A_k = Σ_ṡs,k Σ_s,k⁻¹ (by Cholesky solves, no explicit inverse),
/// b_k = μ_ṡ,k − A_k μ_s,k, the inverse U_k = L_k⁻¹ of the Cholesky factor
/// of Σ_s,k (a triangular solve; the Mahalanobis distance is then |U_k (s − μ)|²,
/// a product without divisions) and log(π_k) − ½ log det(2π Σ_s,k).
/// Components of weight 0 are kept for the accessors but never evaluated. Immutable; copies share the compiled data,
/// so copy it and use it from any number of threads (one workspace each).
class GmrPolicy {
 public:
  /// @throws InvalidArgument when a state block is not positive definite or
  ///         so ill-conditioned that A_k is not finite.
  explicit GmrPolicy(const Gmm& gmm, GmrEvaluationPath path = GmrEvaluationPath::kAutomatic);

  int state_dim() const;
  /// K, including weight-0 components.
  int num_components() const;
  /// True when Evaluate runs the fixed-size |S| = 3 kernel.
  bool uses_fixed_size_path() const;

  /// A workspace sized for this policy.
  GmrWorkspace MakeWorkspace() const;

  /// ṡ = Σ_k h_k(s)(A_k s + b_k), with h_k computed in the log domain
  /// (log-sum-exp with the maximum subtracted; one exp() per component).
  /// Real-time safe: noexcept, no heap allocation.
  ///
  /// Far from every component the responsibilities do not underflow to 0/0:
  /// the largest log term is subtracted first, so h_k tends to the indicator
  /// of the component with the smallest Mahalanobis distance (the quadratic
  /// term dominates log π_k − ½ log det) and ṡ follows that component's
  /// linear system; e.g. s = (1e150, 1e150, 1e150) gives h = one-hot and
  /// ṡ = A_k s + b_k, all finite. Only when even the Mahalanobis distances
  /// overflow double range (|s − μ| ≳ 1e154 σ) does the kernel pick the
  /// nearest component from rescaled distances and report
  /// kNearestComponentFallback. The output is finite whenever the followed
  /// A_k s + b_k is representable.
  ///
  /// Returns kInvalidInput, with velocity and every optional output zeroed
  /// (at whatever size they have), when s has the wrong size or a non-finite
  /// entry, when velocity or an optional output has the wrong size, or when
  /// the workspace was not made for a policy of this shape.
  /// @param s         state, length state_dim (metres, object frame). May
  ///                  alias velocity. Pass contiguous storage: a strided
  ///                  expression makes Eigen::Ref copy it on the heap.
  /// @param workspace from MakeWorkspace() of this policy (or one of equal size).
  /// @param velocity  output ṡ, length state_dim (m/s); must be pre-sized.
  [[nodiscard]] GmrStatus Evaluate(const Eigen::Ref<const Eigen::VectorXd>& s,
                                   GmrWorkspace& workspace,
                                   Eigen::Ref<Eigen::VectorXd> velocity,
                                   const GmrOutputs& outputs = {}) const noexcept;

  /// Convenience for non-real-time callers: allocates a result.
  /// @throws InvalidArgument on wrong size or non-finite s.
  Eigen::VectorXd Evaluate(const Eigen::Ref<const Eigen::VectorXd>& s) const;

  /// A_k (|S|×|S|, 1/s) and b_k (|S|, m/s) of component k, 0 <= k < K.
  /// @throws InvalidArgument for k out of range.
  const Eigen::MatrixXd& RegressionMatrix(int k) const;
  const Eigen::VectorXd& RegressionOffset(int k) const;
  /// π_k of component k as compiled (0 means it is never evaluated).
  /// @throws InvalidArgument for k out of range.
  double ComponentWeight(int k) const;

 private:
  struct Compiled;
  std::shared_ptr<const Compiled> compiled_;
};

/// The conditional distribution of the remaining dimensions of a Gmm given
/// the values of some dimensions: itself a Gmm-like mixture. General
/// conditioning (any input indices), not real-time; used for interop checks.
struct ConditionalMixture {
  Eigen::VectorXd weights;
  std::vector<Eigen::VectorXd> means;
  std::vector<Eigen::MatrixXd> covariances;
  /// Σ_k w_k μ_k (empty when there are no components).
  Eigen::VectorXd Mean() const;
  /// Σ_k w_k (Σ_k + (μ_k − μ̄)(μ_k − μ̄)ᵀ), the mixture's total covariance.
  Eigen::MatrixXd Covariance() const;
};

/// Conditions `gmm` on x[input_indices] = values. The output dimensions are the
/// others, in increasing order. Weights are π_k N(values; μ_in,k, Σ_in,k)
/// normalised in the log domain; weight-0 components keep weight 0. Empty
/// input_indices give the mixture itself. As in GmrPolicy::Evaluate, values
/// so far away that every Mahalanobis distance overflows put all weight on
/// the nearest component.
/// @throws InvalidArgument for out-of-range/duplicate indices, no output
///         dimension left, size mismatch, non-finite values, or a component
///         whose input block is not positive definite (possible for a
///         kRegression model conditioned on velocity dimensions).
ConditionalMixture Condition(const Gmm& gmm, const std::vector<int>& input_indices,
                             const Eigen::Ref<const Eigen::VectorXd>& values);

}  // namespace boptgmm
