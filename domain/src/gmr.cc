#include "boptgmm/domain/gmr.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include <Eigen/Cholesky>

#include "boptgmm/domain/errors.h"

namespace boptgmm {
namespace {

constexpr double kLogTwoPi = 1.8378770664093454835606594728112;
constexpr double kInfinity = std::numeric_limits<double>::infinity();
// Rescales s − μ when Mahalanobis distances overflow. A power of two, so the
// scaling is exact and the nearest component is the same as unscaled.
constexpr double kFarScale = 0x1p-600;

// One component's precomputed terms. D is 3 for the fixed-size kernel and
// Eigen::Dynamic for the general one; both kernels run the same template, so
// they do the same arithmetic in the same order. The fields read by the
// density pass come first.
template <int D>
struct ComponentModel {
  using Vector = Eigen::Matrix<double, D, 1>;
  using Matrix = Eigen::Matrix<double, D, D>;
  Vector state_mean;
  // U = L⁻¹ (lower triangular, zeros above) for the Cholesky factor L of Σ_s,
  // so the Mahalanobis distance is |U (s − μ)|². A product instead of a
  // substitution: no divisions and no serial dependency on the real-time path.
  Matrix whitening;
  // log π − ½ log det(2π Σ_s).
  double log_normaliser = 0.0;
  Matrix regression;
  Vector offset;
  // Σ_ṡ|s = Σ_ṡ − A Σ_sṡ.
  Matrix conditional_covariance;
  // Index k of the component in the Gmm.
  int index = 0;
};

// Scratch vectors and accumulators of one evaluation. The fixed-size kernel
// keeps them on the stack; the general one in the workspace, sized once.
template <int D>
struct Scratch {
  using Vector = Eigen::Matrix<double, D, 1>;
  using Matrix = Eigen::Matrix<double, D, D>;
  explicit Scratch(int d)
      : state(d), work(d), prediction(d), velocity(d), spread(d), weighted(d),
        jacobian(d, d), covariance(d, d) {}
  Vector state;
  Vector work;
  Vector prediction;
  Vector velocity;
  Vector spread;
  Vector weighted;
  Matrix jacobian;
  Matrix covariance;
};

// The loop bound: a compile-time constant for the fixed-size kernel, so its
// loops unroll completely.
template <int D>
constexpr int LoopBound(int runtime_dim) {
  return D == Eigen::Dynamic ? runtime_dim : D;
}

// |U (scale·s − scale·μ)|², leaving the whitened vector in `work`. Row i of U
// reads entries <= i only, so the rows are done from the last one up, in place.
template <int D>
double WhitenedSquaredDistance(const ComponentModel<D>& c,
                               const typename ComponentModel<D>::Vector& s, double scale, int d,
                               typename ComponentModel<D>::Vector& work) {
  for (int i = 0; i < d; ++i) work(i) = scale * s(i) - scale * c.state_mean(i);
  double distance = 0.0;
  for (int i = d - 1; i >= 0; --i) {
    double z = c.whitening(i, 0) * work(0);
    for (int l = 1; l <= i; ++l) z += c.whitening(i, l) * work(l);
    work(i) = z;
    distance += z * z;
  }
  return distance;
}

// m = A s + b, the products summed before the offset is added.
template <int D>
void Predict(const ComponentModel<D>& c, const typename ComponentModel<D>::Vector& s, int d,
             typename ComponentModel<D>::Vector& prediction) {
  for (int i = 0; i < d; ++i) {
    double sum = c.regression(i, 0) * s(0);
    for (int l = 1; l < d; ++l) sum += c.regression(i, l) * s(l);
    prediction(i) = sum + c.offset(i);
  }
}

[[noreturn]] void Fail(const std::string& what) { throw InvalidArgument(what); }

std::string FormatVector(const Eigen::Ref<const Eigen::VectorXd>& v) {
  std::ostringstream out;
  out.precision(17);
  out << "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) out << (i ? ", " : "") << v(i);
  out << "]";
  return out.str();
}

// Everything a workspace holds (GmrWorkspace::Buffers is private, and the
// kernels below are free functions).
struct EvaluationBuffers {
  EvaluationBuffers(int d, int active, int all)
      : state_dim(d), num_active(active), num_components(all), log_terms(active),
        whitened(d, active), predictions(d, active), scratch(d) {}
  int state_dim;
  int num_active;
  int num_components;
  // Per active component: log ρ_k, then (in place) h_k.
  Eigen::VectorXd log_terms;
  // Per active component: z_k = U_k (s − μ_k) and m_k = A_k s + b_k, kept
  // only when a Jacobian or covariance is requested.
  Eigen::MatrixXd whitened;
  Eigen::MatrixXd predictions;
  Scratch<Eigen::Dynamic> scratch;
};

}  // namespace

struct GmrWorkspace::Buffers : EvaluationBuffers {
  using EvaluationBuffers::EvaluationBuffers;
};

GmrWorkspace::GmrWorkspace() = default;
GmrWorkspace::~GmrWorkspace() = default;
GmrWorkspace::GmrWorkspace(GmrWorkspace&&) noexcept = default;
GmrWorkspace& GmrWorkspace::operator=(GmrWorkspace&&) noexcept = default;

struct GmrPolicy::Compiled {
  int state_dim = 0;
  int num_components = 0;
  Eigen::VectorXd weights;
  // Every component, for the accessors.
  std::vector<Eigen::MatrixXd> regression;
  std::vector<Eigen::VectorXd> offset;
  // Components of positive weight only, in Gmm order.
  std::vector<ComponentModel<Eigen::Dynamic>> general;
  // The same, fixed-size, when the |S| = 3 kernel is in use (else empty).
  std::vector<ComponentModel<3>> fixed3;
};

namespace {

// Far beyond double range from every component: choose the component with the
// smallest Mahalanobis distance of the rescaled difference and follow it.
template <int D>
GmrStatus FollowNearest(const std::vector<ComponentModel<D>>& components, Scratch<D>& scratch,
                        Eigen::Ref<Eigen::VectorXd> velocity, const GmrOutputs& outputs) {
  const int d = LoopBound<D>(static_cast<int>(scratch.state.size()));
  std::size_t nearest = 0;
  double nearest_distance = kInfinity;
  for (std::size_t j = 0; j < components.size(); ++j) {
    const double distance =
        WhitenedSquaredDistance(components[j], scratch.state, kFarScale, d, scratch.work);
    // NaN (overflow even after rescaling) compares false: never chosen.
    if (distance < nearest_distance) {
      nearest_distance = distance;
      nearest = j;
    }
  }
  const ComponentModel<D>& c = components[nearest];
  Predict(c, scratch.state, d, scratch.velocity);
  velocity = scratch.velocity;
  if (outputs.responsibilities) {
    outputs.responsibilities->setZero();
    (*outputs.responsibilities)(c.index) = 1.0;
  }
  // h is locally constant there, so the Jacobian is the component's A.
  if (outputs.jacobian) *outputs.jacobian = c.regression;
  if (outputs.conditional_covariance) *outputs.conditional_covariance = c.conditional_covariance;
  return GmrStatus::kNearestComponentFallback;
}

// The GMR kernel shared by both paths; scratch.state already holds s.
template <int D>
GmrStatus EvaluateKernel(const std::vector<ComponentModel<D>>& components,
                         EvaluationBuffers& buffers, Scratch<D>& scratch,
                         Eigen::Ref<Eigen::VectorXd> velocity, const GmrOutputs& outputs) {
  const int d = LoopBound<D>(buffers.state_dim);
  const int n = static_cast<int>(components.size());
  const bool keep_terms = outputs.jacobian != nullptr || outputs.conditional_covariance != nullptr;
  double* const log_terms = buffers.log_terms.data();
  double* const whitened = buffers.whitened.data();
  double* const predictions = buffers.predictions.data();

  // 1. log ρ_k = log π_k + log N(s; μ_k, Σ_k) and their maximum.
  double max_log_term = -kInfinity;
  for (int j = 0; j < n; ++j) {
    const ComponentModel<D>& c = components[j];
    double log_term =
        c.log_normaliser - 0.5 * WhitenedSquaredDistance(c, scratch.state, 1.0, d, scratch.work);
    // NaN comes only from an overflowed whitening (inf − inf): infinitely far.
    if (!(log_term > -kInfinity)) log_term = -kInfinity;
    log_terms[j] = log_term;
    max_log_term = std::max(max_log_term, log_term);
    if (keep_terms) {
      for (int i = 0; i < d; ++i) whitened[j * d + i] = scratch.work(i);
    }
  }
  if (!(max_log_term > -kInfinity)) return FollowNearest(components, scratch, velocity, outputs);

  // 2. h_k = ρ_k / Σ ρ (max subtracted, so the sum is >= 1) and ṁ = Σ h_k m_k.
  double total = 0.0;
  scratch.velocity.setZero();
  for (int j = 0; j < n; ++j) {
    const double weight = std::exp(log_terms[j] - max_log_term);
    log_terms[j] = weight;
    total += weight;
    Predict(components[j], scratch.state, d, scratch.prediction);
    for (int i = 0; i < d; ++i) scratch.velocity(i) += weight * scratch.prediction(i);
    if (keep_terms) {
      for (int i = 0; i < d; ++i) predictions[j * d + i] = scratch.prediction(i);
    }
  }
  const double inverse_total = 1.0 / total;
  for (int i = 0; i < d; ++i) scratch.velocity(i) *= inverse_total;
  for (int j = 0; j < n; ++j) log_terms[j] *= inverse_total;

  if (outputs.responsibilities) {
    outputs.responsibilities->setZero();
    for (int j = 0; j < n; ++j) (*outputs.responsibilities)(components[j].index) = log_terms[j];
  }

  // 3. Jacobian Σ h_k (A_k − (m_k − ṁ)(Σ_k⁻¹(s − μ_k))ᵀ) and covariance
  //    Σ h_k (Σ_ṡ|s,k + (m_k − ṁ)(m_k − ṁ)ᵀ). Components with h = 0 are
  //    skipped: their terms can be huge and 0·inf is NaN.
  if (keep_terms) {
    scratch.jacobian.setZero();
    scratch.covariance.setZero();
    for (int j = 0; j < n; ++j) {
      const double h = log_terms[j];
      if (h == 0.0) continue;
      const ComponentModel<D>& c = components[j];
      for (int i = 0; i < d; ++i) {
        scratch.spread(i) = predictions[j * d + i] - scratch.velocity(i);
        scratch.weighted(i) = h * scratch.spread(i);
      }
      if (outputs.jacobian) {
        // Σ_k⁻¹ (s − μ_k) = Uᵀ z_k: entry l sums rows i >= l of U.
        for (int l = 0; l < d; ++l) {
          double g = c.whitening(l, l) * whitened[j * d + l];
          for (int i = l + 1; i < d; ++i) g += c.whitening(i, l) * whitened[j * d + i];
          scratch.work(l) = g;
        }
        for (int l = 0; l < d; ++l) {
          for (int i = 0; i < d; ++i) {
            scratch.jacobian(i, l) +=
                h * c.regression(i, l) - scratch.weighted(i) * scratch.work(l);
          }
        }
      }
      if (outputs.conditional_covariance) {
        for (int l = 0; l < d; ++l) {
          for (int i = 0; i < d; ++i) {
            scratch.covariance(i, l) +=
                h * c.conditional_covariance(i, l) + scratch.weighted(i) * scratch.spread(l);
          }
        }
      }
    }
    if (outputs.jacobian) *outputs.jacobian = scratch.jacobian;
    if (outputs.conditional_covariance) *outputs.conditional_covariance = scratch.covariance;
  }
  velocity = scratch.velocity;
  return GmrStatus::kOk;
}

template <int D>
ComponentModel<D> ConvertModel(const ComponentModel<Eigen::Dynamic>& general) {
  ComponentModel<D> model;
  model.state_mean = general.state_mean;
  model.whitening = general.whitening;
  model.log_normaliser = general.log_normaliser;
  model.regression = general.regression;
  model.offset = general.offset;
  model.conditional_covariance = general.conditional_covariance;
  model.index = general.index;
  return model;
}

int CheckedIndex(int k, int num_components, const char* accessor) {
  if (k < 0 || k >= num_components) {
    Fail(std::string("GmrPolicy::") + accessor + ": component " + std::to_string(k) +
         " out of range [0, " + std::to_string(num_components) + ")");
  }
  return k;
}

}  // namespace

GmrPolicy::GmrPolicy(const Gmm& gmm, GmrEvaluationPath path) {
  auto compiled = std::make_shared<Compiled>();
  const int d = gmm.state_dim();
  const int num_components = gmm.num_components();
  compiled->state_dim = d;
  compiled->num_components = num_components;
  compiled->weights = gmm.weights();
  for (int k = 0; k < num_components; ++k) {
    const Eigen::MatrixXd state_covariance = gmm.StateCovariance(k);
    const Eigen::MatrixXd cross_covariance = gmm.CrossCovariance(k);  // Σ_ṡs
    const Eigen::LLT<Eigen::MatrixXd> llt(state_covariance);
    const Eigen::MatrixXd cholesky = llt.matrixL();
    if (llt.info() != Eigen::Success || !cholesky.allFinite() ||
        cholesky.diagonal().minCoeff() <= 0.0) {
      Fail("GmrPolicy: state covariance of component " + std::to_string(k) +
           " is not positive definite");
    }
    // A Σ_s = Σ_ṡs, i.e. Σ_s Aᵀ = Σ_sṡ: two triangular solves, no inverse.
    const Eigen::MatrixXd regression = llt.solve(cross_covariance.transpose()).transpose();
    const Eigen::VectorXd offset = gmm.VelocityMean(k) - regression * gmm.StateMean(k);
    if (!regression.allFinite() || !offset.allFinite()) {
      Fail("GmrPolicy: regression of component " + std::to_string(k) +
           " is not finite; its state covariance is too ill-conditioned");
    }
    compiled->regression.push_back(regression);
    compiled->offset.push_back(offset);
    const double weight = gmm.weights()(k);
    if (!(weight > 0.0)) continue;  // log π = −inf: never contributes.

    ComponentModel<Eigen::Dynamic> model;
    model.state_mean = gmm.StateMean(k);
    // L⁻¹ by a triangular solve against the identity.
    model.whitening = llt.matrixL().solve(Eigen::MatrixXd::Identity(d, d));
    model.whitening.triangularView<Eigen::StrictlyUpper>().setZero();
    if (!model.whitening.allFinite()) {
      Fail("GmrPolicy: the inverse Cholesky factor of component " + std::to_string(k) +
           " is not finite; its state covariance is too ill-conditioned");
    }
    model.log_normaliser =
        std::log(weight) -
        0.5 * (d * kLogTwoPi + 2.0 * cholesky.diagonal().array().log().sum());
    model.regression = regression;
    model.offset = offset;
    // Σ_ṡ − Σ_ṡs Σ_s⁻¹ Σ_sṡ = Σ_ṡ − WᵀW with W = L⁻¹ Σ_sṡ: symmetric by construction.
    const Eigen::MatrixXd whitened_cross =
        llt.matrixL().solve(Eigen::MatrixXd(cross_covariance.transpose()));
    model.conditional_covariance = gmm.VelocityCovariance(k);
    model.conditional_covariance.noalias() -= whitened_cross.transpose() * whitened_cross;
    model.index = k;
    compiled->general.push_back(std::move(model));
  }
  if (path == GmrEvaluationPath::kAutomatic && d == 3) {
    compiled->fixed3.reserve(compiled->general.size());
    for (const auto& model : compiled->general) compiled->fixed3.push_back(ConvertModel<3>(model));
  }
  compiled_ = std::move(compiled);
}

int GmrPolicy::state_dim() const { return compiled_->state_dim; }
int GmrPolicy::num_components() const { return compiled_->num_components; }
bool GmrPolicy::uses_fixed_size_path() const { return !compiled_->fixed3.empty(); }

GmrWorkspace GmrPolicy::MakeWorkspace() const {
  GmrWorkspace workspace;
  workspace.buffers_ = std::make_unique<GmrWorkspace::Buffers>(
      compiled_->state_dim, static_cast<int>(compiled_->general.size()),
      compiled_->num_components);
  return workspace;
}

GmrStatus GmrPolicy::Evaluate(const Eigen::Ref<const Eigen::VectorXd>& s, GmrWorkspace& workspace,
                              Eigen::Ref<Eigen::VectorXd> velocity,
                              const GmrOutputs& outputs) const noexcept {
  const Compiled& c = *compiled_;
  const int d = c.state_dim;
  EvaluationBuffers* buffers = workspace.buffers_.get();
  const bool valid =
      buffers != nullptr && buffers->state_dim == d &&
      buffers->num_active == static_cast<int>(c.general.size()) &&
      buffers->num_components == c.num_components && s.size() == d && s.allFinite() &&
      velocity.size() == d &&
      (!outputs.responsibilities || outputs.responsibilities->size() == c.num_components) &&
      (!outputs.jacobian ||
       (outputs.jacobian->rows() == d && outputs.jacobian->cols() == d)) &&
      (!outputs.conditional_covariance || (outputs.conditional_covariance->rows() == d &&
                                           outputs.conditional_covariance->cols() == d));
  if (!valid) {
    velocity.setZero();
    if (outputs.responsibilities) outputs.responsibilities->setZero();
    if (outputs.jacobian) outputs.jacobian->setZero();
    if (outputs.conditional_covariance) outputs.conditional_covariance->setZero();
    return GmrStatus::kInvalidInput;
  }
  // s is copied first, so velocity may alias it.
  if (!c.fixed3.empty()) {
    Scratch<3> scratch(3);
    scratch.state = s;
    return EvaluateKernel(c.fixed3, *buffers, scratch, velocity, outputs);
  }
  buffers->scratch.state = s;
  return EvaluateKernel(c.general, *buffers, buffers->scratch, velocity, outputs);
}

Eigen::VectorXd GmrPolicy::Evaluate(const Eigen::Ref<const Eigen::VectorXd>& s) const {
  if (s.size() != state_dim()) {
    Fail("GmrPolicy::Evaluate: state has length " + std::to_string(s.size()) + ", expected " +
         std::to_string(state_dim()));
  }
  if (!s.allFinite()) Fail("GmrPolicy::Evaluate: state is not finite: " + FormatVector(s));
  GmrWorkspace workspace = MakeWorkspace();
  Eigen::VectorXd velocity(state_dim());
  static_cast<void>(Evaluate(s, workspace, velocity));
  return velocity;
}

const Eigen::MatrixXd& GmrPolicy::RegressionMatrix(int k) const {
  return compiled_->regression[CheckedIndex(k, compiled_->num_components, "RegressionMatrix")];
}
const Eigen::VectorXd& GmrPolicy::RegressionOffset(int k) const {
  return compiled_->offset[CheckedIndex(k, compiled_->num_components, "RegressionOffset")];
}
double GmrPolicy::ComponentWeight(int k) const {
  return compiled_->weights(CheckedIndex(k, compiled_->num_components, "ComponentWeight"));
}

Eigen::VectorXd ConditionalMixture::Mean() const {
  if (means.empty()) return {};
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(means.front().size());
  for (std::size_t k = 0; k < means.size(); ++k) mean += weights(k) * means[k];
  return mean;
}

Eigen::MatrixXd ConditionalMixture::Covariance() const {
  if (means.empty()) return {};
  const Eigen::VectorXd mean = Mean();
  Eigen::MatrixXd covariance = Eigen::MatrixXd::Zero(mean.size(), mean.size());
  for (std::size_t k = 0; k < means.size(); ++k) {
    const Eigen::VectorXd spread = means[k] - mean;
    covariance += weights(k) * (covariances[k] + spread * spread.transpose());
  }
  return covariance;
}

ConditionalMixture Condition(const Gmm& gmm, const std::vector<int>& input_indices,
                             const Eigen::Ref<const Eigen::VectorXd>& values) {
  const int joint_dim = gmm.joint_dim();
  const int num_inputs = static_cast<int>(input_indices.size());
  // Validate the split of the dimensions.
  std::vector<bool> is_input(joint_dim, false);
  for (int index : input_indices) {
    if (index < 0 || index >= joint_dim) {
      Fail("Condition: input index " + std::to_string(index) + " out of range [0, " +
           std::to_string(joint_dim) + ")");
    }
    if (is_input[index]) Fail("Condition: input index " + std::to_string(index) + " repeated");
    is_input[index] = true;
  }
  if (num_inputs == joint_dim) {
    Fail("Condition: all " + std::to_string(joint_dim) +
         " dimensions are inputs; no output dimension left");
  }
  if (values.size() != num_inputs) {
    Fail("Condition: " + std::to_string(num_inputs) + " input indices but " +
         std::to_string(values.size()) + " values");
  }
  if (!values.allFinite()) Fail("Condition: values are not finite: " + FormatVector(values));
  std::vector<int> output_indices;
  for (int i = 0; i < joint_dim; ++i) {
    if (!is_input[i]) output_indices.push_back(i);
  }
  const int num_outputs = static_cast<int>(output_indices.size());

  const int num_components = gmm.num_components();
  ConditionalMixture result;
  result.weights = Eigen::VectorXd::Zero(num_components);
  Eigen::VectorXd log_terms = Eigen::VectorXd::Constant(num_components, -kInfinity);
  // Rescaled Mahalanobis distances, for the far-away fallback.
  Eigen::VectorXd far_distances = Eigen::VectorXd::Constant(num_components, kInfinity);
  for (int k = 0; k < num_components; ++k) {
    const Eigen::VectorXd& mean = gmm.means()[k];
    const Eigen::MatrixXd& covariance = gmm.covariances()[k];
    Eigen::VectorXd mean_in(num_inputs), mean_out(num_outputs);
    Eigen::MatrixXd cov_in(num_inputs, num_inputs), cov_out(num_outputs, num_outputs);
    Eigen::MatrixXd cov_in_out(num_inputs, num_outputs);
    for (int a = 0; a < num_inputs; ++a) {
      mean_in(a) = mean(input_indices[a]);
      for (int b = 0; b < num_inputs; ++b) {
        cov_in(a, b) = covariance(input_indices[a], input_indices[b]);
      }
      for (int b = 0; b < num_outputs; ++b) {
        cov_in_out(a, b) = covariance(input_indices[a], output_indices[b]);
      }
    }
    for (int a = 0; a < num_outputs; ++a) {
      mean_out(a) = mean(output_indices[a]);
      for (int b = 0; b < num_outputs; ++b) {
        cov_out(a, b) = covariance(output_indices[a], output_indices[b]);
      }
    }
    const Eigen::LLT<Eigen::MatrixXd> llt(cov_in);
    if (num_inputs > 0 && (llt.info() != Eigen::Success ||
                           llt.matrixLLT().diagonal().minCoeff() <= 0.0)) {
      Fail("Condition: the input block of component " + std::to_string(k) +
           " is not positive definite");
    }
    // μ_out + Σ_oi Σ_ii⁻¹ (x − μ_in), Σ_oo − Σ_oi Σ_ii⁻¹ Σ_io, by Cholesky solves.
    const Eigen::VectorXd whitened_values = llt.matrixL().solve(values - mean_in);
    const Eigen::MatrixXd whitened_cross = llt.matrixL().solve(cov_in_out);
    result.means.push_back(mean_out + whitened_cross.transpose() * whitened_values);
    Eigen::MatrixXd conditional = cov_out - whitened_cross.transpose() * whitened_cross;
    result.covariances.push_back(0.5 * (conditional + conditional.transpose()));

    const double weight = gmm.weights()(k);
    if (!(weight > 0.0)) continue;
    const double log_det =
        num_inputs > 0 ? 2.0 * llt.matrixLLT().diagonal().array().log().sum() : 0.0;
    const double log_term = std::log(weight) - 0.5 * (num_inputs * kLogTwoPi + log_det +
                                                      whitened_values.squaredNorm());
    if (log_term > -kInfinity) log_terms(k) = log_term;
    const Eigen::VectorXd far = llt.matrixL().solve(kFarScale * values - kFarScale * mean_in);
    const double far_distance = far.squaredNorm();
    if (far_distance < kInfinity) far_distances(k) = far_distance;
  }
  const double max_log_term = log_terms.maxCoeff();
  if (max_log_term > -kInfinity) {
    result.weights = (log_terms.array() - max_log_term).exp().matrix();
    result.weights /= result.weights.sum();
  } else {
    // Every distance overflowed: all weight on the nearest component (the
    // first one of positive weight when even the rescaled distances overflow).
    Eigen::Index nearest = 0;
    while (!(gmm.weights()(nearest) > 0.0)) ++nearest;
    for (int k = 0; k < num_components; ++k) {
      if (far_distances(k) < far_distances(nearest)) nearest = k;
    }
    result.weights(nearest) = 1.0;
  }
  return result;
}

}  // namespace boptgmm
