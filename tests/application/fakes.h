#pragma once
// In-memory implementations of the application's ports, for use-case tests
// and as the reference implementation in the port contract suites.

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <catch2/catch.hpp>

#include "boptgmm/application/ports/demo_sink.h"
#include "boptgmm/application/ports/demo_source.h"
#include "boptgmm/application/ports/point_source.h"
#include "boptgmm/application/ports/policy_store.h"
#include "boptgmm/application/ports/velocity_sink.h"
#include "boptgmm/domain/errors.h"

namespace boptgmm::testing {

/// Returns fixed demonstrations, or throws ExternalError(failure) when set.
class FakeDemoSource final : public DemoSource {
 public:
  explicit FakeDemoSource(std::vector<Demonstration> demos, std::string name = "fake-demos")
      : demos_(std::move(demos)), name_(std::move(name)) {}

  std::optional<std::string> failure;
  int load_count = 0;

 private:
  std::vector<Demonstration> DoLoad() override {
    ++load_count;
    if (failure) throw ExternalError(*failure);
    return demos_;
  }
  std::string DoDescribe() const override { return name_; }

  std::vector<Demonstration> demos_;
  std::string name_;
};

/// Keeps the last saved demonstrations.
class FakeDemoSink final : public DemoSink {
 public:
  std::optional<std::vector<Demonstration>> saved;

 private:
  void DoSave(const std::vector<Demonstration>& demos) override { saved = demos; }
  std::string DoDescribe() const override { return "fake-demo-sink"; }
};

/// Keeps one document in memory; Load() before any Save() throws
/// ExternalError, as a missing file would. save_failure makes Save() throw.
class InMemoryPolicyStore final : public PolicyStore {
 public:
  std::optional<PolicyDocument> document;
  std::optional<std::string> save_failure;
  int save_count = 0;
  int load_count = 0;

 private:
  void DoSave(const PolicyDocument& d) override {
    if (save_failure) throw ExternalError(*save_failure);
    ++save_count;
    document = d;
  }
  PolicyDocument DoLoad() override {
    ++load_count;
    if (!document) throw ExternalError("memory: no policy stored");
    return *document;
  }
  std::string DoDescribe() const override { return "memory"; }
};

/// Returns fixed points (whatever their shape, so a test can play a broken
/// adapter) and records the state_dim it was asked for.
class FakePointSource final : public PointSource {
 public:
  explicit FakePointSource(Eigen::MatrixXd points) : points_(std::move(points)) {}
  std::optional<int> requested_state_dim;

 private:
  Eigen::MatrixXd DoLoad(int state_dim) override {
    requested_state_dim = state_dim;
    return points_;
  }
  std::string DoDescribe() const override { return "fake-points"; }

  Eigen::MatrixXd points_;
};

/// Keeps what was written.
class RecordingVelocitySink final : public VelocitySink {
 public:
  std::optional<Eigen::MatrixXd> written;

 private:
  void DoWrite(const Eigen::MatrixXd& velocities) override { written = velocities; }
  std::string DoDescribe() const override { return "recording-sink"; }
};

/// Matches an exception whose what() contains `part` (Catch2 2's Message
/// matcher only compares whole messages).
class MessageContainsMatcher final : public Catch::MatcherBase<std::exception> {
 public:
  explicit MessageContainsMatcher(std::string part) : part_(std::move(part)) {}
  bool match(const std::exception& e) const override {
    return std::string(e.what()).find(part_) != std::string::npos;
  }
  std::string describe() const override { return "message contains \"" + part_ + "\""; }

 private:
  std::string part_;
};

inline MessageContainsMatcher MessageContains(std::string part) {
  return MessageContainsMatcher(std::move(part));
}

/// Exact equality of every field of two documents.
inline bool SameDocument(const PolicyDocument& a, const PolicyDocument& b) {
  const EmSummary& sa = a.fit.summary;
  const EmSummary& sb = b.fit.summary;
  const EmOptions& oa = a.fit.options;
  const EmOptions& ob = b.fit.options;
  return a.gmm == b.gmm && a.gmm.state_dim() == b.gmm.state_dim() &&
         oa.num_components == ob.num_components && oa.max_iter == ob.max_iter &&
         oa.tol == ob.tol && oa.reg_covar == ob.reg_covar && oa.n_init == ob.n_init &&
         a.fit.training_rows.velocity_estimate == b.fit.training_rows.velocity_estimate &&
         sa.converged == sb.converged && sa.iterations == sb.iterations &&
         sa.mean_log_likelihood == sb.mean_log_likelihood && sa.bic == sb.bic &&
         sa.aic == sb.aic && sa.best_init == sb.best_init &&
         sa.log_likelihood_trace == sb.log_likelihood_trace &&
         a.fit.num_demonstrations == b.fit.num_demonstrations &&
         a.fit.num_samples == b.fit.num_samples &&
         a.provenance.software_version == b.provenance.software_version &&
         a.provenance.created_utc == b.provenance.created_utc &&
         a.provenance.demo_file == b.provenance.demo_file &&
         a.provenance.seed == b.provenance.seed && a.provenance.command == b.provenance.command;
}

/// A mixture of gains.size() components over [s, ṡ] with |S| = state_dim whose component k
/// has ṡ ≈ A_k s + b with A_k = gains[k]·I; the joint covariances are
/// [[Σ, Σ A_kᵀ], [A_k Σ, A_k Σ A_kᵀ + 0.01 I]] with Σ = 0.04 I, so positive
/// definite. Stable exactly when every gain is negative.
inline Gmm MakeLinearGmm(int state_dim, const std::vector<double>& gains) {
  const int k_count = static_cast<int>(gains.size());
  const int d = 2 * state_dim;
  // Element-wise loops: GCC 12 warns falsely (-Warray-bounds) on vectorised
  // Eigen expressions over these tiny dynamic sizes.
  Eigen::VectorXd weights(k_count);
  for (int k = 0; k < k_count; ++k) weights(k) = 1.0 / k_count;
  std::vector<Eigen::VectorXd> means;
  std::vector<Eigen::MatrixXd> covariances;
  for (int k = 0; k < k_count; ++k) {
    const double g = gains[static_cast<std::size_t>(k)];
    Eigen::VectorXd mean(d);
    for (int i = 0; i < state_dim; ++i) {
      mean(i) = 0.1 * (k + 1) + 0.01 * i;
      mean(state_dim + i) = g * mean(i);
    }
    // With Σ and A_k multiples of I every block is a multiple of I.
    Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(d, d);
    for (int i = 0; i < state_dim; ++i) {
      cov(i, i) = 0.04;
      cov(i, state_dim + i) = cov(state_dim + i, i) = 0.04 * g;
      cov(state_dim + i, state_dim + i) = 0.04 * g * g + 0.01;
    }
    means.push_back(mean);
    covariances.push_back(cov);
  }
  return Gmm(weights, means, covariances, state_dim);
}

/// A complete document around `gmm` with recognisable field values.
inline PolicyDocument MakeDocument(Gmm gmm) {
  FitRecord fit;
  fit.options.num_components = gmm.num_components();
  fit.options.max_iter = 77;
  fit.options.tol = 1.0 / 3.0;
  fit.options.reg_covar = 1e-7;
  fit.options.n_init = 4;
  fit.training_rows.velocity_estimate = VelocityEstimate::kCentralDifference;
  fit.summary.converged = true;
  fit.summary.iterations = 12;
  fit.summary.mean_log_likelihood = 0.1 + 0.2;  // not exactly 0.3: tests the round trip
  fit.summary.bic = -1234.5678901234567;
  fit.summary.aic = 5e-324;  // the smallest subnormal
  fit.summary.best_init = 2;
  fit.summary.log_likelihood_trace = {-3.0, -1.25, 0.1 + 0.2, 1e300};
  fit.num_demonstrations = 7;
  fit.num_samples = 654;
  Provenance provenance;
  provenance.software_version = "9.8.7";
  provenance.created_utc = "2024-05-01T12:00:00.000Z";
  provenance.demo_file = "dir with space/demos \"quoted\".csv";
  provenance.seed = 18446744073709551615ull;  // UINT64_MAX survives JSON
  provenance.command = "bopt-gmm fit --demos 'a b.csv' --components 3 ünïcode";
  return PolicyDocument{std::move(gmm), fit, provenance};
}

}  // namespace boptgmm::testing
