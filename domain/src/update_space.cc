#include "boptgmm/domain/update_space.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <sstream>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>

#include "boptgmm/domain/errors.h"

namespace boptgmm {
namespace {

// Entries this far (relative to the box width) outside the box are rounding
// from FromUnit and are clamped; further out is misuse.
constexpr double kBoundTolerance = 1e-12;
// Beyond this condition number of the eigenvector matrix, Q Λ Q⁻¹ loses more
// than half the digits: the cross block is treated as defective.
constexpr double kMaxEigenvectorCondition = 1e8;

constexpr std::string_view kOperatorNames[] = {"weights", "means", "eig", "rxyz", "rank1"};

std::string Number(double value) {
  std::ostringstream out;
  out.precision(17);
  out << value;
  return out.str();
}

std::string_view Trim(std::string_view text) {
  const auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
  while (!text.empty() && is_space(text.front())) text.remove_prefix(1);
  while (!text.empty() && is_space(text.back())) text.remove_suffix(1);
  return text;
}

bool* OperatorFlag(UpdateOperators& operators, std::string_view name) {
  if (name == "weights") return &operators.weights;
  if (name == "means") return &operators.means;
  if (name == "eig") return &operators.eig;
  if (name == "rxyz") return &operators.rxyz;
  if (name == "rank1") return &operators.rank1;
  return nullptr;
}

// "x"/"y"/"z" for 3-D states, indices otherwise.
std::string AxisName(int axis, int state_dim) {
  if (state_dim == 3) return std::string(1, static_cast<char>('x' + axis));
  return std::to_string(axis);
}

bool IsPositiveDefinite(const Eigen::MatrixXd& m) {
  return Eigen::LLT<Eigen::MatrixXd>(m).info() == Eigen::Success;
}

// R = Rz(yaw) · Ry(pitch) · Rx(roll).
Eigen::Matrix3d RotationXyz(double roll, double pitch, double yaw) {
  const double cr = std::cos(roll), sr = std::sin(roll);
  const double cp = std::cos(pitch), sp = std::sin(pitch);
  const double cy = std::cos(yaw), sy = std::sin(yaw);
  Eigen::Matrix3d rx, ry, rz;
  rx << 1, 0, 0, 0, cr, -sr, 0, sr, cr;
  ry << cp, 0, sp, 0, 1, 0, -sp, 0, cp;
  rz << cy, -sy, 0, sy, cy, 0, 0, 0, 1;
  return rz * ry * rx;
}

UpdateResult Invalid(std::string reason) {
  UpdateResult result;
  result.invalid_reason = std::move(reason);
  return result;
}

bool CheckPositive(const char* field, double value, std::string* error) {
  if (std::isfinite(value) && value > 0.0) return true;
  if (error) *error = std::string(field) + " must be finite and > 0, got " + Number(value);
  return false;
}

}  // namespace

// ---------------------------------------------------------------------------
// UpdateOperators

UpdateOperators UpdateOperators::Parse(std::string_view text) {
  // Built by appending: GCC 12 warns falsely (-Wrestrict) on "\"" + string.
  std::string quoted(1, '"');
  quoted.append(text).push_back('"');
  UpdateOperators operators;
  if (Trim(text).empty()) {
    throw InvalidArgument("UpdateOperators::Parse: no operator in " + quoted +
                          " (known: weights, means, eig, rxyz, rank1)");
  }
  std::string_view rest = text;
  while (true) {
    const std::size_t plus = rest.find('+');
    const std::string_view token = Trim(rest.substr(0, plus));
    if (token.empty()) {
      throw InvalidArgument("UpdateOperators::Parse: empty operator name in " + quoted);
    }
    bool* flag = OperatorFlag(operators, token);
    if (flag == nullptr) {
      throw InvalidArgument("UpdateOperators::Parse: unknown operator '" + std::string(token) +
                            "' in " + quoted + " (known: weights, means, eig, rxyz, rank1)");
    }
    if (*flag) {
      throw InvalidArgument("UpdateOperators::Parse: operator '" + std::string(token) +
                            "' appears twice in " + quoted);
    }
    *flag = true;
    if (plus == std::string_view::npos) break;
    rest.remove_prefix(plus + 1);
  }
  return operators;
}

std::string UpdateOperators::ToString() const {
  const bool flags[] = {weights, means, eig, rxyz, rank1};
  std::string text;
  for (int i = 0; i < 5; ++i) {
    if (!flags[i]) continue;
    if (!text.empty()) text += '+';
    text += kOperatorNames[i];
  }
  return text;
}

// ---------------------------------------------------------------------------
// UpdateSpaceOptions

bool UpdateSpaceOptions::IsValid(std::string* error) const {
  const UpdateOperators& ops = operators;
  if (!(ops.weights || ops.means || ops.eig || ops.rxyz || ops.rank1)) {
    if (error) *error = "operators must name at least one operator, got none";
    return false;
  }
  if (!CheckPositive("weight_bound", weight_bound, error)) return false;
  if (!CheckPositive("weight_floor", weight_floor, error)) return false;
  if (!CheckPositive("mean_bound", mean_bound, error)) return false;
  if (!CheckPositive("velocity_mean_bound", velocity_mean_bound, error)) return false;
  if (!CheckPositive("sigma", sigma, error)) return false;
  if ((ops.eig || ops.rank1) && !(sigma < 1.0)) {
    if (error) {
      *error = "sigma must be < 1 with eig or rank1 (factors 1 - sigma must stay positive), got " +
               Number(sigma);
    }
    return false;
  }
  if (ops.rxyz && !(sigma <= std::numbers::pi)) {
    if (error) *error = "sigma must be <= pi with rxyz (angles in radians), got " + Number(sigma);
    return false;
  }
  if (block != CovarianceBlock::kState && block != CovarianceBlock::kCross) {
    if (error) *error = "block is not a CovarianceBlock value: " + std::to_string(static_cast<int>(block));
    return false;
  }
  return true;
}

// ---------------------------------------------------------------------------
// UpdateSpace: layout and cache

UpdateSpace::UpdateSpace(Gmm base, UpdateSpaceOptions options)
    : base_(std::move(base)), options_(std::move(options)) {
  std::string error;
  if (!options_.IsValid(&error)) throw InvalidArgument("UpdateSpace: invalid options: " + error);
  const UpdateOperators& ops = options_.operators;
  const int k_count = base_.num_components();
  const int n = base_.state_dim();
  if (ops.rxyz && n != 3) {
    throw InvalidArgument("UpdateSpace: rxyz needs state_dim 3 (Euler angles rotate 3-D space), got " +
                          std::to_string(n) + "; use eig or rank1 instead");
  }

  // Layout: operator by operator, component by component.
  std::vector<double> lower, upper, identity;
  const auto add = [&](std::string name, double lo, double hi, double neutral) {
    names_.push_back(std::move(name));
    lower.push_back(lo);
    upper.push_back(hi);
    identity.push_back(neutral);
  };
  const double sigma = options_.sigma;
  if (ops.weights) {
    weights_offset_ = static_cast<int>(names_.size());
    for (int k = 0; k < k_count; ++k) {
      add("w" + std::to_string(k), -options_.weight_bound, options_.weight_bound, 0.0);
    }
  }
  if (ops.means) {
    means_offset_ = static_cast<int>(names_.size());
    means_stride_ = options_.means_include_velocity ? 2 * n : n;
    for (int k = 0; k < k_count; ++k) {
      const std::string prefix = "mu" + std::to_string(k) + ".";
      for (int i = 0; i < n; ++i) {
        add(prefix + AxisName(i, n), -options_.mean_bound, options_.mean_bound, 0.0);
      }
      if (!options_.means_include_velocity) continue;
      for (int i = 0; i < n; ++i) {
        add(prefix + "v" + AxisName(i, n), -options_.velocity_mean_bound,
            options_.velocity_mean_bound, 0.0);
      }
    }
  }
  if (ops.eig) {
    eig_offset_ = static_cast<int>(names_.size());
    for (int k = 0; k < k_count; ++k) {
      for (int i = 0; i < n; ++i) {
        add("eig" + std::to_string(k) + "." + std::to_string(i), 1.0 - sigma, 1.0 + sigma, 1.0);
      }
    }
  }
  if (ops.rxyz) {
    rxyz_offset_ = static_cast<int>(names_.size());
    for (int k = 0; k < k_count; ++k) {
      const std::string prefix = "rot" + std::to_string(k) + ".";
      for (const char* angle : {"roll", "pitch", "yaw"}) add(prefix + angle, -sigma, sigma, 0.0);
    }
  }
  if (ops.rank1) {
    rank1_offset_ = static_cast<int>(names_.size());
    for (int k = 0; k < k_count; ++k) {
      for (int i = 0; i < n; ++i) {
        add("rank1_" + std::to_string(k) + "." + std::to_string(i), 1.0 - sigma, 1.0 + sigma, 1.0);
      }
    }
  }
  const auto to_vector = [](const std::vector<double>& v) {
    return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size())));
  };
  lower_ = to_vector(lower);
  upper_ = to_vector(upper);
  identity_ = to_vector(identity);

  // Decompose each component's base block once.
  if (!(ops.eig || ops.rank1)) return;
  // Σ_ṡs = Q Λ Q⁻¹ in coordinate order (see CovarianceBlock::kCross).
  const auto decompose_cross = [n](const Eigen::MatrixXd& block, int k, ComponentCache& cache) {
    const Eigen::EigenSolver<Eigen::MatrixXd> solver(block);
    if (solver.info() != Eigen::Success) {
      cache.eig_defect = "component " + std::to_string(k) +
                         ": the eigen-decomposition of the cross block did not converge";
      return;
    }
    const Eigen::VectorXcd values = solver.eigenvalues();
    const Eigen::MatrixXcd vectors = solver.eigenvectors();
    // Slots are a real eigenvalue or a conjugate pair (adjacent in the
    // solver's output); sorting whole slots keeps pairs adjacent.
    struct Slot {
      int first;
      int size;
    };
    std::vector<Slot> slots;
    for (int i = 0; i < n;) {
      const int size = (values(i).imag() != 0.0 && i + 1 < n) ? 2 : 1;
      slots.push_back({i, size});
      i += size;
    }
    std::stable_sort(slots.begin(), slots.end(), [&](const Slot& a, const Slot& b) {
      const std::complex<double> va = values(a.first), vb = values(b.first);
      if (va.real() != vb.real()) return va.real() < vb.real();
      return std::abs(va.imag()) < std::abs(vb.imag());
    });
    Eigen::VectorXcd sorted_values(n);
    Eigen::MatrixXcd sorted_vectors(n, n);
    std::vector<int> partner(n);
    int position = 0;
    for (const Slot& slot : slots) {
      for (int j = 0; j < slot.size; ++j) {
        sorted_values(position + j) = values(slot.first + j);
        sorted_vectors.col(position + j) = vectors.col(slot.first + j);
        partner[position + j] = slot.size == 2 ? position + 1 - j : position + j;
      }
      position += slot.size;
    }
    const Eigen::JacobiSVD<Eigen::MatrixXcd> svd(sorted_vectors);
    const double smallest = svd.singularValues()(n - 1);
    const double condition = svd.singularValues()(0) / smallest;
    if (!(smallest > 0.0) || !(condition <= kMaxEigenvectorCondition)) {
      cache.eig_defect = "component " + std::to_string(k) +
                         ": the cross block is (nearly) defective: its eigenvector matrix is "
                         "ill-conditioned (condition number " + Number(condition) + " > " +
                         Number(kMaxEigenvectorCondition) + "), so eig cannot scale it";
      return;
    }
    cache.inverse_eigenvectors = sorted_vectors.partialPivLu().inverse();
    cache.eigenvalues = std::move(sorted_values);
    cache.eigenvectors = std::move(sorted_vectors);
    cache.partner = std::move(partner);
  };
  const bool state_block = options_.block == CovarianceBlock::kState;
  cache_.resize(k_count);
  for (int k = 0; k < k_count; ++k) {
    ComponentCache& cache = cache_[k];
    const Eigen::MatrixXd block = state_block ? base_.StateCovariance(k) : base_.CrossCovariance(k);
    if (ops.eig && state_block) {
      const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(block);
      // Σ_s is PD (the Gmm guarantees it), so the solver cannot fail on it.
      cache.symmetric_eigenvectors = solver.eigenvectors();
      cache.symmetric_eigenvalues = solver.eigenvalues();
    }
    if (ops.eig && !state_block) decompose_cross(block, k, cache);
    if (ops.rank1) {
      Eigen::MatrixXd off_diagonal = block;
      off_diagonal.diagonal().setZero();
      const Eigen::JacobiSVD<Eigen::MatrixXd> svd(off_diagonal,
                                                  Eigen::ComputeFullU | Eigen::ComputeFullV);
      cache.rank1_singular_value = svd.singularValues()(0);
      cache.rank1_left = svd.matrixU().col(0);
      cache.rank1_right = svd.matrixV().col(0);
    }
  }
}

// ---------------------------------------------------------------------------
// UpdateSpace: coordinates

Eigen::VectorXd UpdateSpace::Identity() const { return identity_; }

Eigen::VectorXd UpdateSpace::FromUnit(const Eigen::Ref<const Eigen::VectorXd>& unit) const {
  if (unit.size() != dimension()) {
    throw InvalidArgument("UpdateSpace::FromUnit: point has length " + std::to_string(unit.size()) +
                          ", expected " + std::to_string(dimension()));
  }
  for (int i = 0; i < dimension(); ++i) {
    if (!std::isfinite(unit(i))) {
      throw InvalidArgument("UpdateSpace::FromUnit: coordinate " + std::to_string(i) + " (" +
                            names_[i] + ") is " + Number(unit(i)) + ", not finite");
    }
  }
  return lower_ + unit.cwiseProduct(upper_ - lower_);
}

Eigen::VectorXd UpdateSpace::ToUnit(const Eigen::Ref<const Eigen::VectorXd>& update) const {
  if (update.size() != dimension()) {
    throw InvalidArgument("UpdateSpace::ToUnit: update has length " + std::to_string(update.size()) +
                          ", expected " + std::to_string(dimension()));
  }
  for (int i = 0; i < dimension(); ++i) {
    if (!std::isfinite(update(i))) {
      throw InvalidArgument("UpdateSpace::ToUnit: coordinate " + std::to_string(i) + " (" +
                            names_[i] + ") is " + Number(update(i)) + ", not finite");
    }
  }
  return (update - lower_).cwiseQuotient(upper_ - lower_);
}

// ---------------------------------------------------------------------------
// UpdateSpace: Apply

UpdateResult UpdateSpace::Apply(const Eigen::Ref<const Eigen::VectorXd>& update) const {
  // Check, then clamp rounding-level excursions onto the box.
  if (update.size() != dimension()) {
    throw InvalidArgument("UpdateSpace::Apply: update has length " + std::to_string(update.size()) +
                          ", expected " + std::to_string(dimension()) + " (" +
                          options_.operators.ToString() + ")");
  }
  Eigen::VectorXd x(dimension());
  for (int i = 0; i < dimension(); ++i) {
    const double value = update(i);
    const std::string where = "UpdateSpace::Apply: coordinate " + std::to_string(i) + " (" + names_[i] + ") is ";
    if (!std::isfinite(value)) throw InvalidArgument(where + Number(value) + ", not finite");
    const double slack = kBoundTolerance * (upper_(i) - lower_(i));
    if (value < lower_(i) - slack || value > upper_(i) + slack) {
      throw InvalidArgument(where + Number(value) + ", outside [" + Number(lower_(i)) + ", " +
                            Number(upper_(i)) + "]");
    }
    x(i) = std::clamp(value, lower_(i), upper_(i));
  }

  const UpdateOperators& ops = options_.operators;
  const int k_count = base_.num_components();
  const int n = base_.state_dim();
  Eigen::VectorXd weights = base_.weights();
  std::vector<Eigen::VectorXd> means = base_.means();
  std::vector<Eigen::MatrixXd> covariances = base_.covariances();

  // Weights: floored, then renormalised. Δ = 0 keeps the base weights bit for
  // bit (renormalising would move them by the base's rounding of Σω = 1).
  if (ops.weights) {
    const auto delta = x.segment(weights_offset_, k_count);
    if ((delta.array() != 0.0).any()) {
      for (int k = 0; k < k_count; ++k) {
        const double floor = std::min(options_.weight_floor, base_.weights()(k));
        weights(k) = std::max(base_.weights()(k) + delta(k), floor);
      }
      const double sum = weights.sum();
      // Unreachable with weight_floor > 0 (sum ≥ min(ε, max ω) > 0); kept so a
      // degenerate base can never produce a division by zero.
      if (!std::isfinite(sum) || !(sum > 0.0)) {
        return Invalid("weights: the updated weights sum to " + Number(sum) +
                       " and cannot be normalised");
      }
      weights /= sum;
    }
  }

  // Means: additive, state part then (optionally) velocity part.
  if (ops.means) {
    for (int k = 0; k < k_count; ++k) {
      const int offset = means_offset_ + k * means_stride_;
      means[k].head(n) += x.segment(offset, n);
      if (options_.means_include_velocity) means[k].tail(n) += x.segment(offset + n, n);
    }
  }

  // Covariance block: eig, then rxyz, then rank1 on the same block.
  const bool state_block = options_.block == CovarianceBlock::kState;
  if (ops.eig || ops.rxyz || ops.rank1) {
    for (int k = 0; k < k_count; ++k) {
      Eigen::MatrixXd& sigma = covariances[k];
      Eigen::MatrixXd block = state_block ? sigma.topLeftCorner(n, n) : sigma.bottomLeftCorner(n, n);
      bool changed = false;

      if (ops.eig) {
        const ComponentCache& cache = cache_[k];
        Eigen::VectorXd factors = x.segment(eig_offset_ + k * n, n);
        if (!state_block) {
          // A conjugate pair shares the mean of its two factors, keeping the block real.
          const Eigen::VectorXd raw = factors;
          for (int i = 0; i < n && !cache.partner.empty(); ++i) {
            const int j = cache.partner[i];
            if (j != i) factors(i) = 0.5 * (raw(i) + raw(j));
          }
        }
        if ((factors.array() != 1.0).any()) {
          // B + Q diag(λ ⊙ (u − 1)) Q⁻¹ equals Q diag(λ ⊙ u) Q⁻¹ and is the
          // base exactly at u = 1.
          if (state_block) {
            const Eigen::VectorXd scale =
                cache.symmetric_eigenvalues.cwiseProduct(factors - Eigen::VectorXd::Ones(n));
            block += cache.symmetric_eigenvectors * scale.asDiagonal() *
                     cache.symmetric_eigenvectors.transpose();
          } else {
            if (!cache.eig_defect.empty()) return Invalid(cache.eig_defect);
            const Eigen::VectorXcd scale = cache.eigenvalues.cwiseProduct(
                (factors - Eigen::VectorXd::Ones(n)).cast<std::complex<double>>());
            block += (cache.eigenvectors * scale.asDiagonal() * cache.inverse_eigenvectors).real();
          }
          changed = true;
        }
      }

      if (ops.rxyz) {
        const auto angles = x.segment<3>(rxyz_offset_ + 3 * k);
        if ((angles.array() != 0.0).any()) {
          const Eigen::Matrix3d rotation = RotationXyz(angles(0), angles(1), angles(2));
          if (state_block) {
            block = (rotation * block * rotation.transpose()).eval();
          } else {
            block = (rotation * block).eval();
          }
          changed = true;
        }
      }

      if (ops.rank1) {
        const ComponentCache& cache = cache_[k];
        const Eigen::VectorXd excess = x.segment(rank1_offset_ + k * n, n) - Eigen::VectorXd::Ones(n);
        if ((excess.array() != 0.0).any()) {
          // diag(B) + Σ_{i≥2} U_i s_i V_iᵀ + U_1 s_1 (V_1 ⊙ u)ᵀ, written as a
          // correction of the full block (see UpdateOperators::rank1).
          block += cache.rank1_singular_value * cache.rank1_left *
                   cache.rank1_right.cwiseProduct(excess).transpose();
          changed = true;
        }
      }

      if (!changed) continue;
      const std::string component = "component " + std::to_string(k);
      if (!block.allFinite()) {
        return Invalid(component + ": the updated " + (state_block ? "state" : "cross") +
                       " covariance block has a non-finite entry");
      }
      if (state_block) {
        block = (0.5 * (block + block.transpose())).eval();
        if (!IsPositiveDefinite(block)) {
          return Invalid(component + ": the updated state covariance block is not positive definite (" +
                         ops.ToString() + ")");
        }
        sigma.topLeftCorner(n, n) = block;
      } else {
        sigma.bottomLeftCorner(n, n) = block;
        sigma.topRightCorner(n, n) = block.transpose();
      }
    }
  }

  // Every property the Gmm checks was ensured above; a throw here would be a
  // bug, still reported as an invalid update so the optimiser never sees one.
  try {
    UpdateResult result;
    result.gmm.emplace(std::move(weights), std::move(means), std::move(covariances), n,
                       CovarianceRequirement::kRegression);
    return result;
  } catch (const InvalidArgument& e) {
    return Invalid(e.what());
  }
}

}  // namespace boptgmm
