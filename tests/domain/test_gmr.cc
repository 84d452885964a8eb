#include <cmath>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>
#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/gmm.h"
#include "boptgmm/domain/gmr.h"
#include "boptgmm/domain/random.h"
#include "random_gmm.h"
#include "support/allocation_counter.h"

namespace boptgmm {
namespace {

using Catch::Matchers::WithinAbs;

constexpr double kPi = 3.14159265358979323846;

Eigen::VectorXd RandomPoint(RandomEngine& rng, int d, double half_width) {
  Eigen::VectorXd s(d);
  for (int i = 0; i < d; ++i) s(i) = half_width * (2.0 * UniformUnit(rng) - 1.0);
  return s;
}

// Norm-wise relative difference, safe for a zero reference and for entries
// whose squares overflow.
double RelativeDifference(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).stableNorm() / std::max(b.stableNorm(), 1e-300);
}

// Everything one evaluation produces.
struct Evaluation {
  GmrStatus status = GmrStatus::kInvalidInput;
  Eigen::VectorXd velocity;
  Eigen::VectorXd responsibilities;
  Eigen::MatrixXd covariance;
  Eigen::MatrixXd jacobian;
};

Evaluation EvaluateAll(const GmrPolicy& policy, const Eigen::VectorXd& s) {
  const int d = policy.state_dim();
  Evaluation e;
  e.velocity.resize(d);
  e.responsibilities.resize(policy.num_components());
  e.covariance.resize(d, d);
  e.jacobian.resize(d, d);
  GmrWorkspace workspace = policy.MakeWorkspace();
  e.status = policy.Evaluate(s, workspace, e.velocity,
                             {.responsibilities = &e.responsibilities,
                              .conditional_covariance = &e.covariance,
                              .jacobian = &e.jacobian});
  return e;
}

double Mahalanobis(const Gmm& gmm, int k, const Eigen::VectorXd& s) {
  const Eigen::VectorXd diff = s - gmm.StateMean(k);
  return diff.dot(gmm.StateCovariance(k).llt().solve(diff));
}

// The peer example: two unit Gaussians over (x, y), means (0, 1) and (1, 2).
Gmm TwoUnitGaussians() {
  return Gmm(Eigen::Vector2d(0.5, 0.5), {Eigen::Vector2d(0, 1), Eigen::Vector2d(1, 2)},
             {Eigen::Matrix2d::Identity(), Eigen::Matrix2d::Identity()}, 1);
}

// The peer conditioning example.
Gmm CorrelatedPair() {
  Eigen::Matrix2d sigma0, sigma1;
  sigma0 << 0.5, -1.0, -1.0, 5.0;
  sigma1 << 5.0, 1.0, 1.0, 0.5;
  return Gmm(Eigen::Vector2d(0.5, 0.5), {Eigen::Vector2d(0, 1), Eigen::Vector2d(2, -1)},
             {sigma0, sigma1}, 1);
}

}  // namespace

TEST_CASE("GMR predicts the peer library's value for two unit Gaussians", "[domain][gmr]") {
  const GmrPolicy policy(TwoUnitGaussians());
  const Eigen::VectorXd velocity = policy.Evaluate(Eigen::VectorXd::Zero(1));
  REQUIRE(velocity.size() == 1);
  CHECK_THAT(velocity(0), WithinAbs(1.37754067, 1e-8));
  // Closed form (1 + 2 e^{-1/2}) / (1 + e^{-1/2}) to full precision.
  const double e = std::exp(-0.5);
  CHECK_THAT(velocity(0), WithinAbs((1.0 + 2.0 * e) / (1.0 + e), 1e-15));
  // Conditioning gives the same mean.
  const ConditionalMixture mixture =
      Condition(TwoUnitGaussians(), {0}, Eigen::VectorXd::Zero(1));
  CHECK_THAT(mixture.Mean()(0), WithinAbs(1.37754067, 1e-8));
}

TEST_CASE("Condition reproduces the peer library's conditional components", "[domain][gmr]") {
  const Gmm gmm = CorrelatedPair();
  SECTION("on dimension 1 = 1") {
    const ConditionalMixture m = Condition(gmm, {1}, Eigen::VectorXd::Constant(1, 1.0));
    REQUIRE(m.means.size() == 2);
    REQUIRE(m.means[0].size() == 1);
    CHECK_THAT(m.means[0](0), WithinAbs(0.0, 1e-12));
    CHECK_THAT(m.covariances[0](0, 0), WithinAbs(0.3, 1e-12));
    // Component 1: 2 + (1/0.5)(1 + 1) = 6, variance 5 − 1/0.5 = 3.
    CHECK_THAT(m.means[1](0), WithinAbs(6.0, 1e-12));
    CHECK_THAT(m.covariances[1](0, 0), WithinAbs(3.0, 1e-12));
    // Weights ∝ N(1; 1, 5) and N(1; −1, 0.5).
    const double w0 = std::exp(-0.5 * std::log(2 * kPi * 5.0));
    const double w1 = std::exp(-0.5 * std::log(2 * kPi * 0.5) - 0.5 * 4.0 / 0.5);
    CHECK_THAT(m.weights(0), WithinAbs(w0 / (w0 + w1), 1e-14));
    CHECK_THAT(m.weights.sum(), WithinAbs(1.0, 1e-15));
  }
  SECTION("on dimension 0 = 2") {
    const ConditionalMixture m = Condition(gmm, {0}, Eigen::VectorXd::Constant(1, 2.0));
    CHECK_THAT(m.means[1](0), WithinAbs(-1.0, 1e-12));
    CHECK_THAT(m.covariances[1](0, 0), WithinAbs(0.3, 1e-12));
    // Component 0: 1 + (−1/0.5)(2 − 0) = −3, variance 5 − 1/0.5 = 3.
    CHECK_THAT(m.means[0](0), WithinAbs(-3.0, 1e-12));
    CHECK_THAT(m.covariances[0](0, 0), WithinAbs(3.0, 1e-12));
  }
}

TEST_CASE("Condition handles any subset of dimensions and rejects misuse", "[domain][gmr]") {
  RandomEngine rng(11);
  const Gmm gmm = testing::RandomSkillGmm(rng, 4, 3);
  SECTION("outputs are the remaining dimensions in increasing order") {
    // Condition on {4, 0} and compare with the textbook formulas on the
    // permuted joint (inputs first).
    const std::vector<int> inputs = {4, 0};
    const std::vector<int> outputs = {1, 2, 3, 5};
    const Eigen::Vector2d values(0.03, -0.02);
    const ConditionalMixture m = Condition(gmm, inputs, values);
    REQUIRE(m.weights.size() == 4);
    Eigen::VectorXd log_weights(4);
    for (int k = 0; k < 4; ++k) {
      const Eigen::VectorXd& mu = gmm.means()[k];
      const Eigen::MatrixXd& sigma = gmm.covariances()[k];
      Eigen::Vector2d mu_in;
      Eigen::Matrix2d s_in;
      Eigen::VectorXd mu_out(4);
      Eigen::MatrixXd s_out(4, 4), s_oi(4, 2);
      for (int a = 0; a < 2; ++a) {
        mu_in(a) = mu(inputs[a]);
        for (int b = 0; b < 2; ++b) s_in(a, b) = sigma(inputs[a], inputs[b]);
      }
      for (int a = 0; a < 4; ++a) {
        mu_out(a) = mu(outputs[a]);
        for (int b = 0; b < 4; ++b) s_out(a, b) = sigma(outputs[a], outputs[b]);
        for (int b = 0; b < 2; ++b) s_oi(a, b) = sigma(outputs[a], inputs[b]);
      }
      const Eigen::Matrix2d s_in_inverse = s_in.inverse();
      const Eigen::VectorXd mean = mu_out + s_oi * s_in_inverse * (values - mu_in);
      const Eigen::MatrixXd cov = s_out - s_oi * s_in_inverse * s_oi.transpose();
      CHECK(RelativeDifference(m.means[k], mean) < 1e-12);
      CHECK(RelativeDifference(m.covariances[k], cov) < 1e-11);
      log_weights(k) = std::log(gmm.weights()(k)) - 0.5 * std::log((2 * kPi * s_in).determinant()) -
                       0.5 * (values - mu_in).dot(s_in_inverse * (values - mu_in));
    }
    const Eigen::VectorXd expected = (log_weights.array() - log_weights.maxCoeff()).exp().matrix();
    CHECK(RelativeDifference(m.weights, expected / expected.sum()) < 1e-12);
  }
  SECTION("no inputs gives the mixture itself") {
    const ConditionalMixture m = Condition(gmm, {}, Eigen::VectorXd(0));
    CHECK(RelativeDifference(m.weights, gmm.weights()) < 1e-15);
    CHECK(m.means[2] == gmm.means()[2]);
  }
  SECTION("misuse throws InvalidArgument") {
    CHECK_THROWS_AS(Condition(gmm, {6}, Eigen::VectorXd::Zero(1)), InvalidArgument);
    CHECK_THROWS_AS(Condition(gmm, {-1}, Eigen::VectorXd::Zero(1)), InvalidArgument);
    CHECK_THROWS_AS(Condition(gmm, {1, 1}, Eigen::VectorXd::Zero(2)), InvalidArgument);
    CHECK_THROWS_AS(Condition(gmm, {1, 2}, Eigen::VectorXd::Zero(1)), InvalidArgument);
    CHECK_THROWS_AS(Condition(gmm, {0, 1, 2, 3, 4, 5}, Eigen::VectorXd::Zero(6)),
                    InvalidArgument);
    CHECK_THROWS_AS(
        Condition(gmm, {0}, Eigen::VectorXd::Constant(1, std::numeric_limits<double>::quiet_NaN())),
        InvalidArgument);
  }
  SECTION("far-away values put all weight on the nearest component") {
    const ConditionalMixture m = Condition(gmm, {0, 1, 2}, Eigen::VectorXd::Constant(3, 1e200));
    REQUIRE(m.weights.allFinite());
    CHECK(m.weights.sum() == 1.0);
    CHECK(m.weights.maxCoeff() == 1.0);
  }
}

TEST_CASE("The compiled regression terms match their definitions", "[domain][gmr]") {
  RandomEngine rng(3);
  const Gmm gmm = testing::RandomSkillGmm(rng, 3, 3);
  const GmrPolicy policy(gmm);
  CHECK(policy.state_dim() == 3);
  CHECK(policy.num_components() == 3);
  CHECK(policy.uses_fixed_size_path());
  CHECK_FALSE(GmrPolicy(gmm, GmrEvaluationPath::kGeneral).uses_fixed_size_path());
  for (int k = 0; k < 3; ++k) {
    const Eigen::MatrixXd a = gmm.CrossCovariance(k) * gmm.StateCovariance(k).inverse();
    CHECK(RelativeDifference(policy.RegressionMatrix(k), a) < 1e-12);
    CHECK(RelativeDifference(policy.RegressionOffset(k),
                             gmm.VelocityMean(k) - a * gmm.StateMean(k)) < 1e-12);
    CHECK(policy.ComponentWeight(k) == gmm.weights()(k));
  }
  CHECK_THROWS_AS(policy.RegressionMatrix(3), InvalidArgument);
  CHECK_THROWS_AS(policy.RegressionOffset(-1), InvalidArgument);
}

TEST_CASE("Evaluate allocates nothing on the heap", "[domain][gmr]") {
  SECTION("the counter does count allocations") {
    std::int64_t vector_count = 0;
    std::int64_t eigen_count = 0;
    {
      testing::ScopedAllocationCount count;
      std::vector<double> values(100, 1.0);
      testing::KeepAlive(values.data());
      vector_count = count.count();
    }
    {
      testing::ScopedAllocationCount count;
      Eigen::VectorXd values = Eigen::VectorXd::Ones(100);
      testing::KeepAlive(values.data());
      eigen_count = count.count();
    }
    // The allocating convenience overload, inside the domain library.
    const GmrPolicy policy(TwoUnitGaussians());
    std::int64_t convenience_count = 0;
    {
      testing::ScopedAllocationCount count;
      const Eigen::VectorXd velocity = policy.Evaluate(Eigen::VectorXd::Zero(1));
      testing::KeepAlive(velocity.data());
      convenience_count = count.count();
    }
    CHECK(vector_count == 1);
    CHECK(eigen_count == 1);
    CHECK(convenience_count >= 2);
  }
  RandomEngine rng(5);
  for (const int d : {3, 2, 4}) {
    const Gmm gmm = testing::RandomSkillGmm(rng, 5, d);
    for (const GmrEvaluationPath path :
         {GmrEvaluationPath::kAutomatic, GmrEvaluationPath::kGeneral}) {
      const GmrPolicy policy(gmm, path);
      GmrWorkspace workspace = policy.MakeWorkspace();
      Eigen::VectorXd s = RandomPoint(rng, d, 0.1);
      Eigen::VectorXd velocity(d), responsibilities(5);
      Eigen::MatrixXd covariance(d, d), jacobian(d, d);
      const GmrOutputs all = {.responsibilities = &responsibilities,
                              .conditional_covariance = &covariance,
                              .jacobian = &jacobian};
      const Eigen::VectorXd far = Eigen::VectorXd::Constant(d, 1e200);
      const Eigen::VectorXd nan =
          Eigen::VectorXd::Constant(d, std::numeric_limits<double>::quiet_NaN());
      int ok = 0;
      std::int64_t allocations = 0;
      {
        testing::ScopedAllocationCount count;
        ok += policy.Evaluate(s, workspace, velocity) == GmrStatus::kOk;
        ok += policy.Evaluate(s, workspace, velocity, all) == GmrStatus::kOk;
        ok += policy.Evaluate(far, workspace, velocity, all) ==
              GmrStatus::kNearestComponentFallback;
        ok += policy.Evaluate(nan, workspace, velocity, all) == GmrStatus::kInvalidInput;
        // In place: velocity aliases the state.
        ok += policy.Evaluate(s, workspace, s, all) == GmrStatus::kOk;
        allocations = count.count();
      }
      INFO("state_dim " << d << ", fixed-size path " << policy.uses_fixed_size_path());
      CHECK(ok == 5);
      CHECK(allocations == 0);
    }
  }
}

TEST_CASE("The |S| = 3 fast path equals the general path", "[domain][gmr]") {
  RandomEngine rng(20240611);
  double worst = 0.0;
  for (const int num_components : {1, 3, 5, 7}) {
    for (int model = 0; model < 5; ++model) {
      const Gmm gmm = testing::RandomSkillGmm(rng, num_components, 3);
      const GmrPolicy fast(gmm);
      const GmrPolicy general(gmm, GmrEvaluationPath::kGeneral);
      REQUIRE(fast.uses_fixed_size_path());
      for (int query = 0; query < 50; ++query) {
        // Mostly near the components, some far out.
        const double half_width = query % 10 == 0 ? 10.0 : 0.15;
        const Eigen::VectorXd s = RandomPoint(rng, 3, half_width);
        const Evaluation a = EvaluateAll(fast, s);
        const Evaluation b = EvaluateAll(general, s);
        REQUIRE(a.status == GmrStatus::kOk);
        REQUIRE(b.status == GmrStatus::kOk);
        worst = std::max({worst, RelativeDifference(a.velocity, b.velocity),
                          RelativeDifference(a.responsibilities, b.responsibilities),
                          RelativeDifference(a.jacobian, b.jacobian),
                          RelativeDifference(a.covariance, b.covariance)});
      }
    }
  }
  INFO("largest relative difference " << worst);
  CHECK(worst < 1e-12);
}

TEST_CASE("Far from every component GMR follows the nearest one", "[domain][gmr]") {
  RandomEngine rng(8);
  const Gmm gmm = testing::RandomSkillGmm(rng, 5, 3);
  for (const GmrEvaluationPath path :
       {GmrEvaluationPath::kAutomatic, GmrEvaluationPath::kGeneral}) {
    const GmrPolicy policy(gmm, path);
    for (const double distance : {1e150, -1e150, 1e200, 1e300}) {
      const Eigen::VectorXd s = Eigen::Vector3d(distance, 0.5 * distance, -0.25 * distance);
      const Evaluation e = EvaluateAll(policy, s);
      // 1e150 still fits a squared distance in double range; beyond it the
      // rescaled fallback takes over.
      const GmrStatus expected_status = std::abs(distance) < 1e154
                                            ? GmrStatus::kOk
                                            : GmrStatus::kNearestComponentFallback;
      INFO("distance " << distance);
      CHECK(e.status == expected_status);
      REQUIRE(e.velocity.allFinite());
      REQUIRE(e.responsibilities.allFinite());
      REQUIRE(e.jacobian.allFinite());
      REQUIRE(e.covariance.allFinite());
      // The nearest by Mahalanobis distance, computed at a scale where it fits.
      int nearest = 0;
      for (int k = 1; k < 5; ++k) {
        if (Mahalanobis(gmm, k, s / distance) < Mahalanobis(gmm, nearest, s / distance)) {
          nearest = k;
        }
      }
      CHECK(e.responsibilities(nearest) == 1.0);
      CHECK(e.responsibilities.sum() == 1.0);
      const Eigen::VectorXd expected =
          policy.RegressionMatrix(nearest) * s + policy.RegressionOffset(nearest);
      CHECK(RelativeDifference(e.velocity, expected) < 1e-12);
      CHECK(RelativeDifference(e.jacobian, policy.RegressionMatrix(nearest)) < 1e-12);
    }
  }
}

TEST_CASE("Invalid input gives kInvalidInput and zero output, never a throw", "[domain][gmr]") {
  RandomEngine rng(9);
  const Gmm gmm = testing::RandomSkillGmm(rng, 3, 3);
  const GmrPolicy policy(gmm);
  GmrWorkspace workspace = policy.MakeWorkspace();
  Eigen::VectorXd velocity = Eigen::VectorXd::Ones(3);
  Eigen::VectorXd responsibilities = Eigen::VectorXd::Ones(3);
  Eigen::MatrixXd jacobian = Eigen::MatrixXd::Ones(3, 3);
  const GmrOutputs outputs = {.responsibilities = &responsibilities, .jacobian = &jacobian};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();

  SECTION("non-finite state") {
    for (const Eigen::Vector3d& s : {Eigen::Vector3d(0, nan, 0), Eigen::Vector3d(inf, 0, 0)}) {
      velocity.setOnes();
      CHECK(policy.Evaluate(s, workspace, velocity, outputs) == GmrStatus::kInvalidInput);
      CHECK(velocity.isZero(0.0));
      CHECK(responsibilities.isZero(0.0));
      CHECK(jacobian.isZero(0.0));
    }
    CHECK_THROWS_AS(policy.Evaluate(Eigen::Vector3d(nan, 0, 0)), InvalidArgument);
  }
  SECTION("wrong sizes") {
    CHECK(policy.Evaluate(Eigen::VectorXd::Zero(2), workspace, velocity) ==
          GmrStatus::kInvalidInput);
    CHECK(velocity.isZero(0.0));
    Eigen::VectorXd short_velocity = Eigen::VectorXd::Ones(2);
    CHECK(policy.Evaluate(Eigen::VectorXd::Zero(3), workspace, short_velocity) ==
          GmrStatus::kInvalidInput);
    CHECK(short_velocity.isZero(0.0));
    Eigen::VectorXd short_responsibilities(2);
    CHECK(policy.Evaluate(Eigen::VectorXd::Zero(3), workspace, velocity,
                          {.responsibilities = &short_responsibilities}) ==
          GmrStatus::kInvalidInput);
    CHECK_THROWS_AS(policy.Evaluate(Eigen::VectorXd::Zero(4)), InvalidArgument);
  }
  SECTION("a workspace of another shape or none") {
    const GmrPolicy other(testing::RandomSkillGmm(rng, 4, 3));
    GmrWorkspace other_workspace = other.MakeWorkspace();
    CHECK(policy.Evaluate(Eigen::VectorXd::Zero(3), other_workspace, velocity) ==
          GmrStatus::kInvalidInput);
    GmrWorkspace empty;
    CHECK(policy.Evaluate(Eigen::VectorXd::Zero(3), empty, velocity) == GmrStatus::kInvalidInput);
    // A moved workspace keeps working; the moved-from one is refused.
    GmrWorkspace moved = std::move(workspace);
    CHECK(policy.Evaluate(Eigen::VectorXd::Zero(3), moved, velocity) == GmrStatus::kOk);
    CHECK(policy.Evaluate(Eigen::VectorXd::Zero(3), workspace, velocity) ==
          GmrStatus::kInvalidInput);
  }
}

TEST_CASE("The analytic Jacobian matches central finite differences", "[domain][gmr]") {
  RandomEngine rng(13);
  double worst = 0.0;
  for (const int d : {3, 2}) {
    const Gmm gmm = testing::RandomSkillGmm(rng, 5, d);
    const GmrPolicy policy(gmm);
    for (int query = 0; query < 20; ++query) {
      const Eigen::VectorXd s = RandomPoint(rng, d, 0.1);
      const Evaluation e = EvaluateAll(policy, s);
      REQUIRE(e.status == GmrStatus::kOk);
      Eigen::MatrixXd numeric(d, d);
      const double step = 1e-6;
      for (int j = 0; j < d; ++j) {
        Eigen::VectorXd plus = s, minus = s;
        plus(j) += step;
        minus(j) -= step;
        numeric.col(j) = (policy.Evaluate(plus) - policy.Evaluate(minus)) / (2 * step);
      }
      worst = std::max(worst, RelativeDifference(e.jacobian, numeric));
    }
  }
  INFO("largest relative difference " << worst);
  CHECK(worst < 1e-6);
}

TEST_CASE("GMR outputs agree with Condition on the state dimensions", "[domain][gmr]") {
  RandomEngine rng(17);
  for (const int d : {3, 2}) {
    const Gmm gmm = testing::RandomSkillGmm(rng, 4, d);
    const GmrPolicy policy(gmm);
    std::vector<int> inputs(d);
    for (int i = 0; i < d; ++i) inputs[i] = i;
    for (int query = 0; query < 10; ++query) {
      const Eigen::VectorXd s = RandomPoint(rng, d, 0.12);
      const Evaluation e = EvaluateAll(policy, s);
      const ConditionalMixture m = Condition(gmm, inputs, s);
      CHECK(RelativeDifference(e.velocity, m.Mean()) < 1e-11);
      CHECK(RelativeDifference(e.responsibilities, m.weights) < 1e-11);
      CHECK(RelativeDifference(e.covariance, m.Covariance()) < 1e-10);
      // Cov is a proper covariance for a proper density.
      CHECK(Eigen::LLT<Eigen::MatrixXd>(e.covariance).info() == Eigen::Success);
    }
  }
}

TEST_CASE("Weight-0 components are skipped", "[domain][gmr]") {
  RandomEngine rng(21);
  const Gmm three = testing::RandomSkillGmm(rng, 3, 3);
  const Eigen::Vector3d zero_middle(three.weights()(0), 0.0,
                                    1.0 - three.weights()(0));
  const Gmm with_zero(zero_middle, three.means(), three.covariances(), 3);
  const Gmm two(Eigen::Vector2d(zero_middle(0), zero_middle(2)),
                {three.means()[0], three.means()[2]},
                {three.covariances()[0], three.covariances()[2]}, 3);
  for (const GmrEvaluationPath path :
       {GmrEvaluationPath::kAutomatic, GmrEvaluationPath::kGeneral}) {
    const GmrPolicy a(with_zero, path);
    const GmrPolicy b(two, path);
    CHECK(a.num_components() == 3);
    CHECK(a.ComponentWeight(1) == 0.0);
    for (int query = 0; query < 10; ++query) {
      // Even at the skipped component's own mean.
      const Eigen::VectorXd s =
          query == 0 ? Eigen::VectorXd(three.StateMean(1)) : RandomPoint(rng, 3, 0.1);
      const Evaluation ea = EvaluateAll(a, s);
      const Evaluation eb = EvaluateAll(b, s);
      CHECK(ea.responsibilities(1) == 0.0);
      CHECK(RelativeDifference(ea.velocity, eb.velocity) < 1e-14);
      CHECK(RelativeDifference(ea.jacobian, eb.jacobian) < 1e-14);
      CHECK(ea.responsibilities(0) == eb.responsibilities(0));
    }
  }
}

TEST_CASE("A regression-only model with an indefinite joint covariance evaluates",
          "[domain][gmr]") {
  // Σ_s = I, Σ_ṡs = 3I, Σ_ṡ = I: the joint matrix is indefinite, the policy
  // ṡ = 3 (s − μ_s) + μ_ṡ is still well defined.
  Eigen::MatrixXd sigma(4, 4);
  sigma << 1, 0, 3, 0, 0, 1, 0, 3, 3, 0, 1, 0, 0, 3, 0, 1;
  const Gmm gmm(Eigen::VectorXd::Ones(1), {Eigen::Vector4d(1, 2, 0.5, -0.5)}, {sigma}, 2,
                CovarianceRequirement::kRegression);
  const GmrPolicy policy(gmm);
  const Evaluation e = EvaluateAll(policy, Eigen::Vector2d(2, 2));
  CHECK(e.status == GmrStatus::kOk);
  CHECK(RelativeDifference(e.velocity, Eigen::Vector2d(3.5, -0.5)) < 1e-15);
  // Σ_ṡ|s = 1 − 9 = −8 per axis: reported as is.
  CHECK_THAT(e.covariance(0, 0), WithinAbs(-8.0, 1e-12));
}

}  // namespace boptgmm
