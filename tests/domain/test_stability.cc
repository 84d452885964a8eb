#include <vector>

#include <catch2/catch.hpp>

#include "boptgmm/domain/gmm.h"
#include "boptgmm/domain/gmr.h"
#include "boptgmm/domain/stability.h"

namespace boptgmm {
namespace {

using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;

// A joint covariance whose regression matrix is exactly `a`: Σ_s = I,
// Σ_ṡs = A, Σ_ṡ = A Aᵀ + I (Schur complement I, so the joint is PD).
Eigen::MatrixXd CovarianceWithRegression(const Eigen::MatrixXd& a) {
  const Eigen::Index d = a.rows();
  Eigen::MatrixXd sigma(2 * d, 2 * d);
  sigma.topLeftCorner(d, d).setIdentity();
  sigma.bottomLeftCorner(d, d) = a;
  sigma.topRightCorner(d, d) = a.transpose();
  sigma.bottomRightCorner(d, d) = a * a.transpose() + Eigen::MatrixXd::Identity(d, d);
  return sigma;
}

Gmm MixtureOf(const std::vector<Eigen::MatrixXd>& regressions, const Eigen::VectorXd& weights) {
  std::vector<Eigen::VectorXd> means;
  std::vector<Eigen::MatrixXd> covariances;
  for (std::size_t k = 0; k < regressions.size(); ++k) {
    const Eigen::Index d = regressions[k].rows();
    means.push_back(Eigen::VectorXd::Constant(2 * d, 0.1 * static_cast<double>(k)));
    covariances.push_back(CovarianceWithRegression(regressions[k]));
  }
  return Gmm(weights, means, covariances, static_cast<int>(regressions.front().rows()));
}

// Eigenvalues −1 (stable as a linear system), but A + Aᵀ = [[−2, 3], [3, −2]]
// has eigenvalues 1 and −5: the quadratic Lyapunov certificate fails.
Eigen::MatrixXd ShearedStable() {
  Eigen::MatrixXd a(2, 2);
  a << -1.0, 3.0, 0.0, -1.0;
  return a;
}

}  // namespace

TEST_CASE("A = -I is negative definite with max eigenvalue -2", "[domain][stability]") {
  const Eigen::MatrixXd minus_identity = -Eigen::MatrixXd::Identity(3, 3);
  const GmrPolicy policy(MixtureOf({minus_identity, minus_identity}, Eigen::Vector2d(0.5, 0.5)));
  REQUIRE(policy.RegressionMatrix(0).isApprox(minus_identity, 1e-14));
  const StabilityReport report = AnalyzeStability(policy);
  REQUIRE(report.components.size() == 2);
  for (const ComponentStability& c : report.components) {
    CHECK_THAT(c.max_symmetric_eigenvalue, WithinAbs(-2.0, 1e-12));
    CHECK(c.negative_definite);
    CHECK(c.active);
  }
  CHECK(report.all_negative_definite);
  CHECK_THAT(report.Report(), Contains("yes"));
  CHECK_THAT(report.Report(), Contains("component 1: max eigenvalue of A+A^T = -2 1/s"));
}

TEST_CASE("A component whose A + A^T has a positive eigenvalue is flagged",
          "[domain][stability]") {
  const Eigen::MatrixXd good = -0.5 * Eigen::MatrixXd::Identity(2, 2);
  const GmrPolicy policy(MixtureOf({good, ShearedStable()}, Eigen::Vector2d(0.5, 0.5)));
  const StabilityReport report = AnalyzeStability(policy);
  REQUIRE(report.components.size() == 2);
  CHECK_THAT(report.components[0].max_symmetric_eigenvalue, WithinAbs(-1.0, 1e-12));
  CHECK(report.components[0].negative_definite);
  CHECK_THAT(report.components[1].max_symmetric_eigenvalue, WithinAbs(1.0, 1e-12));
  CHECK_FALSE(report.components[1].negative_definite);
  CHECK_FALSE(report.all_negative_definite);
  CHECK_THAT(report.Report(), Contains("NO"));
  CHECK_THAT(report.Report(), Contains("component 1: max eigenvalue of A+A^T = 1 1/s, NOT"));
}

TEST_CASE("A weight-0 component is reported but does not count", "[domain][stability]") {
  const Eigen::MatrixXd good = -Eigen::MatrixXd::Identity(2, 2);
  const GmrPolicy policy(MixtureOf({good, ShearedStable()}, Eigen::Vector2d(1.0, 0.0)));
  const StabilityReport report = AnalyzeStability(policy);
  CHECK_FALSE(report.components[1].negative_definite);
  CHECK_FALSE(report.components[1].active);
  CHECK(report.all_negative_definite);
  CHECK_THAT(report.Report(), Contains("weight 0, ignored"));
}

TEST_CASE("A zero eigenvalue is not negative definite", "[domain][stability]") {
  // A skew-symmetric A: pure rotation, A + Aᵀ = 0.
  Eigen::MatrixXd rotation(2, 2);
  rotation << 0.0, -1.0, 1.0, 0.0;
  const StabilityReport report =
      AnalyzeStability(GmrPolicy(MixtureOf({rotation}, Eigen::VectorXd::Ones(1))));
  CHECK_THAT(report.components[0].max_symmetric_eigenvalue, WithinAbs(0.0, 1e-14));
  CHECK_FALSE(report.all_negative_definite);
}

}  // namespace boptgmm
