#pragma once
/// @file
/// Low-dimensional update spaces over a base Gmm: the paper's core idea.
///
/// An update is a vector x in a box [lower, upper] ⊂ R^D. Applying it always
/// starts from the *base* model (updates never accumulate). The box's centre
/// (unit-cube point 0.5^D) is the identity update, i.e. the base policy.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "boptgmm/domain/gmm.h"

namespace boptgmm {

/// Which operators an update space combines. Parsed from strings like
/// "weights", "means+eig", "weights+means+rxyz" (names are case-sensitive).
///
/// Every operator reads the *base* model. Weights and means are independent
/// of the covariance operators. The covariance operators act on the same
/// block (UpdateSpaceOptions::block) and compose in the fixed order
/// eig, then rxyz, then rank1: the block is scaled along the base's
/// eigenvectors, the scaled block is rotated, and the rank-1 term (computed
/// from the base block's decomposition) is added last.
struct UpdateOperators {
  bool weights = false;  ///< ω'_k = max(ω_k + Δ_k, ε) / Σ_j max(ω_j + Δ_j, ε)
  bool means = false;    ///< additive on μ (state part, optionally velocity part)
  bool eig = false;      ///< scale the eigenvalues of a covariance block by u ∈ [1−σ, 1+σ]
  bool rxyz = false;     ///< rotate a covariance block by Euler angles in [−σ, σ], R = Rz·Ry·Rx
  /// The paper appendix's SVD rank-1 update, u ∈ [1−σ, 1+σ]^|S|. With
  /// B − diag(B) = U diag(s) Vᵀ (B the chosen block), the result is
  /// diag(B) + Σ_{i≥2} U_i s_i V_iᵀ + U_1 s_1 (V_1 ⊙ u)ᵀ = B + s_1 U_1 (V_1 ⊙ (u − 1))ᵀ.
  /// The appendix prints only the first and last terms, which is the
  /// identity at u = 1 only when B − diag(B) has rank 1 (never for a
  /// symmetric non-diagonal B: its zero diagonal gives trace 0, hence rank
  /// ≥ 2); keeping the other terms makes u = 1 the identity. On a diagonal
  /// block (s_1 = 0) the operator does nothing.
  bool rank1 = false;

  /// Parses '+'-separated operator names (whitespace around names ignored).
  /// @throws InvalidArgument naming an unknown or repeated operator, or an empty list.
  static UpdateOperators Parse(std::string_view text);
  /// The canonical '+'-joined form, in the order weights, means, eig, rxyz, rank1.
  std::string ToString() const;
  bool operator==(const UpdateOperators&) const = default;
};

/// Which covariance block the eig / rxyz / rank1 operators change.
enum class CovarianceBlock {
  /// Σ_s, as the paper writes it, kept symmetric positive definite: rxyz
  /// rotates as R Σ_s Rᵀ; eig scales the eigenvalues of the symmetric
  /// eigen-decomposition Σ_s = Q Λ Qᵀ, coordinate i scaling the i-th smallest
  /// eigenvalue; rank1 is symmetrised. The cross block Σ_ṡs and Σ_ṡ stay as
  /// they are, so GMR changes through A_k = Σ_ṡs Σ_s⁻¹ and the densities
  /// h_k. The joint matrix can stop being PD (its Schur complement
  /// Σ_ṡ − Σ_ṡs Σ_s⁻¹ Σ_sṡ can turn indefinite); the result then only meets
  /// kRegression, which is all GMR needs.
  kState,
  /// Σ_ṡs and its transpose, as the reference implementation does: R·Σ_ṡs
  /// (rotating the commanded velocity, A_k → R A_k); eig scales the
  /// eigenvalues of the general (complex) decomposition Σ_ṡs = Q Λ Q⁻¹ with
  /// eigenvalues ordered by ascending real part, then ascending |imaginary
  /// part|. A complex-conjugate pair occupies two consecutive coordinates and
  /// is scaled by their mean, which keeps the block real (it equals taking
  /// the real part of Q Λ diag(u) Q⁻¹). A (nearly) defective block, whose
  /// eigenvector matrix has condition number > 1e8, makes every non-identity
  /// eig update invalid. Σ_s never changes; no repair of the joint matrix.
  kCross,
};

/// Bounds and switches of an update space. Defaults are the paper's.
struct UpdateSpaceOptions {
  /// At least one operator.
  UpdateOperators operators = UpdateOperators::Parse("weights+eig");
  /// Δω_k ∈ [−weight_bound, weight_bound].
  double weight_bound = 0.1;
  /// ε, the floor of an updated weight before normalisation (> 0). A base
  /// weight already below ε is its own floor, so the floor never raises a
  /// weight the update did not push down (and Δ = 0 is the identity).
  double weight_floor = 1e-4;
  /// Δμ ∈ [−mean_bound, mean_bound] metres on the state part of each mean.
  double mean_bound = 0.05;
  /// Also shift the velocity part of the means (by ±velocity_mean_bound m/s).
  bool means_include_velocity = false;
  /// > 0 (checked even when unused).
  double velocity_mean_bound = 0.05;
  /// σ of eig, rxyz and rank1: factors in [1−σ, 1+σ], angles in [−σ, σ] rad.
  /// In (0, 1) when eig or rank1 is on (factors stay positive), else in (0, π].
  double sigma = 0.1;
  CovarianceBlock block = CovarianceBlock::kState;

  /// True when every field is usable; otherwise false and, if `error` is not
  /// null, a message naming the field and its value.
  bool IsValid(std::string* error) const;
};

/// The outcome of applying an update: the new model, or why it is invalid
/// (an optimiser scores an invalid update as the worst cost).
struct UpdateResult {
  std::optional<Gmm> gmm;
  /// Empty when valid; otherwise names the component and the broken property.
  std::string invalid_reason;
  bool valid() const { return gmm.has_value(); }
};

/// A D-dimensional parameterisation of updates to one base Gmm.
/// Immutable, copyable and movable. Coordinates are laid out operator by
/// operator (in UpdateOperators::ToString order) and component by component;
/// within a component of `means`, the state part comes before the velocity
/// part. The base's decompositions are computed once, in the constructor.
class UpdateSpace {
 public:
  /// @throws InvalidArgument for invalid options, or rxyz with state_dim != 3.
  UpdateSpace(Gmm base, UpdateSpaceOptions options);

  const Gmm& base() const { return base_; }
  const UpdateSpaceOptions& options() const { return options_; }

  /// D, the number of coordinates.
  int dimension() const { return static_cast<int>(names_.size()); }
  /// One readable name per coordinate: "w2", "mu4.z", "mu4.vz", "eig1.0",
  /// "rot3.yaw", "rank1_2.0" (axes x/y/z when state_dim is 3, else indices).
  const std::vector<std::string>& names() const { return names_; }
  const Eigen::VectorXd& lower() const { return lower_; }
  const Eigen::VectorXd& upper() const { return upper_; }

  /// The update that leaves the base unchanged: 0 for weight, mean and angle
  /// coordinates, 1 for eig and rank1 factors. It is the box centre (up to
  /// one rounding of (lower + upper) / 2), and Apply(Identity()) == base().
  Eigen::VectorXd Identity() const;
  /// lower + unit ⊙ (upper − lower). @throws InvalidArgument on wrong size / non-finite.
  Eigen::VectorXd FromUnit(const Eigen::Ref<const Eigen::VectorXd>& unit) const;
  /// The inverse of FromUnit. @throws InvalidArgument on wrong size / non-finite.
  Eigen::VectorXd ToUnit(const Eigen::Ref<const Eigen::VectorXd>& update) const;

  /// Applies `update` to the base model. The result meets
  /// kJointPositiveDefinite when the joint matrices stay PD (see
  /// Gmm::joint_positive_definite()), otherwise only kRegression; an update
  /// that leaves a state block non-PD or non-finite, weights that cannot be
  /// normalised, or an eig update of a defective cross block is reported
  /// invalid (naming the component) rather than thrown. Entries within the
  /// tolerance outside the box are clamped onto it.
  /// @throws InvalidArgument on wrong size, non-finite entries, or entries
  ///         outside [lower, upper] by more than 1e-12 of the width.
  UpdateResult Apply(const Eigen::Ref<const Eigen::VectorXd>& update) const;

 private:
  Gmm base_;
  UpdateSpaceOptions options_;
  std::vector<std::string> names_;
  Eigen::VectorXd lower_;
  Eigen::VectorXd upper_;
  Eigen::VectorXd identity_;

  // First coordinate of each operator's segment, -1 when it is off.
  int weights_offset_ = -1;
  int means_offset_ = -1;
  int means_stride_ = 0;  // coordinates per component: |S| or 2|S|
  int eig_offset_ = -1;
  int rxyz_offset_ = -1;
  int rank1_offset_ = -1;

  // The base block's decompositions, per component, so Apply only multiplies.
  struct ComponentCache {
    // eig on kState: Σ_s = Q Λ Qᵀ, eigenvalues ascending.
    Eigen::MatrixXd symmetric_eigenvectors;
    Eigen::VectorXd symmetric_eigenvalues;
    // eig on kCross: Σ_ṡs = Q Λ Q⁻¹ in coordinate order; partner[i] is the
    // index of eigenvalue i's conjugate (i itself when it is real).
    Eigen::MatrixXcd eigenvectors;
    Eigen::MatrixXcd inverse_eigenvectors;
    Eigen::VectorXcd eigenvalues;
    std::vector<int> partner;
    // Non-empty when the cross block cannot be eigen-scaled (defective).
    std::string eig_defect;
    // rank1: the leading singular triple of B − diag(B).
    double rank1_singular_value = 0.0;
    Eigen::VectorXd rank1_left;
    Eigen::VectorXd rank1_right;
  };
  std::vector<ComponentCache> cache_;
};

}  // namespace boptgmm
