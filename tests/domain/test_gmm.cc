#include <cmath>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>

#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/gmm.h"

namespace boptgmm {
namespace {

using Catch::Matchers::Contains;

constexpr double kPi = 3.14159265358979323846;

Eigen::MatrixXd Matrix2(double a, double b, double c, double d) {
  return (Eigen::MatrixXd(2, 2) << a, b, c, d).finished();
}

Eigen::VectorXd Vector2(double a, double b) { return (Eigen::VectorXd(2) << a, b).finished(); }

// A 3-component mixture over [x, y] (state_dim = 1) with correlated and
// unequal components, all well inside [−100, 100]².
Gmm HandMadeMixture() {
  return Gmm(Eigen::Vector3d(0.2, 0.5, 0.3),
             {Vector2(-30.0, 10.0), Vector2(5.0, -20.0), Vector2(40.0, 35.0)},
             {Matrix2(25.0, 10.0, 10.0, 16.0), Matrix2(100.0, -30.0, -30.0, 36.0),
              Matrix2(9.0, 0.0, 0.0, 64.0)},
             1);
}

TEST_CASE("Gmm exposes the blocks of [s, s_dot]", "[domain][gmm]") {
  Eigen::MatrixXd sigma(4, 4);
  sigma << 4, 1, 0.5, 0.2,  //
      1, 3, 0.1, 0.3,       //
      0.5, 0.1, 2, 0.4,     //
      0.2, 0.3, 0.4, 1;
  const Eigen::VectorXd mu = (Eigen::VectorXd(4) << 1, 2, 3, 4).finished();
  const Gmm gmm(Eigen::VectorXd::Ones(1), {mu}, {sigma}, 2);
  CHECK(gmm.num_components() == 1);
  CHECK(gmm.state_dim() == 2);
  CHECK(gmm.joint_dim() == 4);
  CHECK(gmm.StateMean(0) == Vector2(1, 2));
  CHECK(gmm.VelocityMean(0) == Vector2(3, 4));
  CHECK(gmm.StateCovariance(0) == Matrix2(4, 1, 1, 3));
  CHECK(gmm.CrossCovariance(0) == Matrix2(0.5, 0.1, 0.2, 0.3));
  CHECK(gmm.VelocityCovariance(0) == Matrix2(2, 0.4, 0.4, 1));
  CHECK(gmm.joint_positive_definite());
}

TEST_CASE("Gmm::LogDensity matches closed forms", "[domain][gmm]") {
  // Standard normal in 2-D at its mean: −log(2π).
  const Gmm standard(Eigen::VectorXd::Ones(1), {Vector2(0, 0)}, {Matrix2(1, 0, 0, 1)}, 1);
  CHECK(standard.LogDensity(Vector2(0, 0)) == Approx(-std::log(2.0 * kPi)).epsilon(1e-14));
  CHECK(standard.LogDensity(Vector2(3, -4)) ==
        Approx(-std::log(2.0 * kPi) - 12.5).epsilon(1e-14));

  // Two equal-weight components far apart: near one mean the other adds nothing.
  const Gmm pair(Eigen::Vector2d(0.5, 0.5), {Vector2(0, 0), Vector2(1000, 0)},
                 {Matrix2(1, 0, 0, 1), Matrix2(1, 0, 0, 1)}, 1);
  CHECK(pair.LogDensity(Vector2(0, 0)) ==
        Approx(std::log(0.5) - std::log(2.0 * kPi)).epsilon(1e-14));
  // Far from both components the log-sum-exp still gives a finite value.
  const double far = pair.LogDensity(Vector2(500, 0));
  CHECK(std::isfinite(far));
  CHECK(far == Approx(-std::log(2.0 * kPi) - 0.5 * 500.0 * 500.0).epsilon(1e-12));

  CHECK_THROWS_WITH(pair.LogDensity(Eigen::VectorXd::Zero(3)), Contains("length 3"));
  CHECK_THROWS_WITH(pair.LogDensity(Vector2(std::nan(""), 0)), Contains("non-finite"));
}

TEST_CASE("a mixture density integrates to 1 over a 201 x 201 grid", "[domain][gmm]") {
  const Gmm gmm = HandMadeMixture();
  // Unit spacing over [−100, 100]²; every component's σ ≥ 3 so the Riemann
  // sum is accurate far beyond the tolerance.
  double integral = 0.0;
  for (int i = -100; i <= 100; ++i) {
    for (int j = -100; j <= 100; ++j) integral += std::exp(gmm.LogDensity(Vector2(i, j)));
  }
  CHECK(integral == Approx(1.0).margin(0.01));
  CHECK(std::abs(integral - 1.0) < 1e-6);
}

TEST_CASE("Gmm validation names the component at fault", "[domain][gmm]") {
  const std::vector<Eigen::VectorXd> means{Vector2(0, 0), Vector2(1, 1)};
  const std::vector<Eigen::MatrixXd> covariances{Matrix2(1, 0, 0, 1), Matrix2(2, 0.5, 0.5, 1)};

  SECTION("weights must sum to 1") {
    CHECK_THROWS_AS(Gmm(Eigen::Vector2d(0.5, 0.4), means, covariances, 1), InvalidArgument);
    CHECK_THROWS_WITH(Gmm(Eigen::Vector2d(0.5, 0.4), means, covariances, 1),
                      Contains("weights sum to 0.9"));
  }
  SECTION("weights must be non-negative") {
    CHECK_THROWS_WITH(Gmm(Eigen::Vector2d(-0.25, 1.25), means, covariances, 1),
                      Contains("weight of component 0 is -0.25"));
  }
  SECTION("means must be finite") {
    std::vector<Eigen::VectorXd> bad = means;
    bad[1](1) = std::numeric_limits<double>::quiet_NaN();
    CHECK_THROWS_WITH(Gmm(Eigen::Vector2d(0.5, 0.5), bad, covariances, 1),
                      Contains("component 1 mean entry 1") && Contains("not finite"));
  }
  SECTION("covariances must be symmetric") {
    std::vector<Eigen::MatrixXd> bad = covariances;
    bad[1](0, 1) = 0.6;
    CHECK_THROWS_WITH(Gmm(Eigen::Vector2d(0.5, 0.5), means, bad, 1),
                      Contains("component 1 covariance is not symmetric"));
  }
  SECTION("covariances must be positive definite") {
    std::vector<Eigen::MatrixXd> bad = covariances;
    bad[0] = Matrix2(1, 2, 2, 1);  // eigenvalues 3 and −1
    CHECK_THROWS_WITH(Gmm(Eigen::Vector2d(0.5, 0.5), means, bad, 1),
                      Contains("component 0") && Contains("not positive definite"));
  }
  SECTION("shapes must agree") {
    CHECK_THROWS_WITH(Gmm(Eigen::Vector2d(0.5, 0.5), {Vector2(0, 0)}, covariances, 1),
                      Contains("2 weights, 1 means"));
    std::vector<Eigen::VectorXd> long_mean = means;
    long_mean[1] = Eigen::VectorXd::Zero(3);
    CHECK_THROWS_WITH(Gmm(Eigen::Vector2d(0.5, 0.5), long_mean, covariances, 1),
                      Contains("component 1 mean has length 3"));
    CHECK_THROWS_WITH(Gmm(Eigen::Vector2d(0.5, 0.5), means, covariances, 0),
                      Contains("state_dim"));
  }
}

TEST_CASE("kRegression accepts an indefinite joint with a definite state block",
          "[domain][gmm]") {
  // Σ_s = 1, Σ_ṡ = 1, Σ_ṡs = 2: the joint has eigenvalues 3 and −1.
  const Eigen::MatrixXd indefinite = Matrix2(1, 2, 2, 1);
  CHECK_THROWS_AS(Gmm(Eigen::VectorXd::Ones(1), {Vector2(0, 0)}, {indefinite}, 1),
                  InvalidArgument);
  const Gmm regression(Eigen::VectorXd::Ones(1), {Vector2(0, 0)}, {indefinite}, 1,
                       CovarianceRequirement::kRegression);
  CHECK_FALSE(regression.joint_positive_definite());
  CHECK_THROWS_WITH(regression.LogDensity(Vector2(0, 0)), Contains("not a density"));
  // The state block itself must stay positive definite.
  CHECK_THROWS_WITH(Gmm(Eigen::VectorXd::Ones(1), {Vector2(0, 0)}, {Matrix2(-1, 0, 0, 1)}, 1,
                        CovarianceRequirement::kRegression),
                    Contains("component 0 state covariance block"));
}

TEST_CASE("Gmm equality is exact", "[domain][gmm]") {
  const Gmm a = HandMadeMixture();
  const Gmm b = HandMadeMixture();
  CHECK(a == b);
  std::vector<Eigen::VectorXd> means = a.means();
  means[2](0) = std::nextafter(means[2](0), 100.0);
  const Gmm c(a.weights(), means, a.covariances(), 1);
  CHECK_FALSE(a == c);
}

}  // namespace
}  // namespace boptgmm
