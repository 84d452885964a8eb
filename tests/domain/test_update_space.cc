#include <algorithm>
#include <cmath>
#include <complex>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <catch2/catch.hpp>

#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/gmm.h"
#include "boptgmm/domain/random.h"
#include "boptgmm/domain/update_space.h"

namespace boptgmm {
namespace {

using Catch::Contains;

// A random SPD matrix of size d, entries of order `scale`.
Eigen::MatrixXd RandomSpd(RandomEngine& rng, int d, double scale) {
  Eigen::MatrixXd a(d, d);
  for (int i = 0; i < d; ++i) {
    for (int j = 0; j < d; ++j) a(i, j) = StandardNormal(rng);
  }
  Eigen::MatrixXd spd = (a * a.transpose() / d + 0.1 * Eigen::MatrixXd::Identity(d, d)) * scale;
  return 0.5 * (spd + spd.transpose());
}

Gmm RandomGmm(RandomEngine& rng, int k_count, int state_dim) {
  Eigen::VectorXd weights(k_count);
  for (int k = 0; k < k_count; ++k) weights(k) = 0.1 + UniformUnit(rng);
  weights /= weights.sum();
  std::vector<Eigen::VectorXd> means;
  std::vector<Eigen::MatrixXd> covariances;
  for (int k = 0; k < k_count; ++k) {
    Eigen::VectorXd mu(2 * state_dim);
    for (int i = 0; i < 2 * state_dim; ++i) mu(i) = 0.1 * StandardNormal(rng);
    means.push_back(mu);
    covariances.push_back(RandomSpd(rng, 2 * state_dim, 0.01));
  }
  return Gmm(weights, means, covariances, state_dim);
}

// One component with the given blocks and zero mean.
Gmm OneComponent(const Eigen::MatrixXd& state, const Eigen::MatrixXd& cross,
                 const Eigen::MatrixXd& velocity) {
  const int n = static_cast<int>(state.rows());
  Eigen::MatrixXd sigma(2 * n, 2 * n);
  sigma << state, cross.transpose(), cross, velocity;
  return Gmm(Eigen::VectorXd::Ones(1), {Eigen::VectorXd::Zero(2 * n)}, {sigma}, n);
}

UpdateSpaceOptions Options(const std::string& operators,
                           CovarianceBlock block = CovarianceBlock::kState) {
  UpdateSpaceOptions options;
  options.operators = UpdateOperators::Parse(operators);
  options.block = block;
  return options;
}

double MaxDifference(const Gmm& a, const Gmm& b) {
  double diff = (a.weights() - b.weights()).cwiseAbs().maxCoeff();
  for (int k = 0; k < a.num_components(); ++k) {
    diff = std::max(diff, (a.means()[k] - b.means()[k]).cwiseAbs().maxCoeff());
    diff = std::max(diff, (a.covariances()[k] - b.covariances()[k]).cwiseAbs().maxCoeff());
  }
  return diff;
}

std::string ThrownMessage(const std::function<void()>& action) {
  try {
    action();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "<no InvalidArgument thrown>";
}

Eigen::VectorXd RandomUnit(RandomEngine& rng, int d) {
  Eigen::VectorXd unit(d);
  for (int i = 0; i < d; ++i) unit(i) = UniformUnit(rng);
  return unit;
}

Eigen::VectorXd RandomCorner(RandomEngine& rng, int d) {
  Eigen::VectorXd unit(d);
  for (int i = 0; i < d; ++i) unit(i) = static_cast<double>(UniformIndex(rng, 2));
  return unit;
}

Eigen::VectorXd SortedEigenvalues(const Eigen::MatrixXd& symmetric) {
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(symmetric).eigenvalues();
}

Eigen::Matrix3d ReferenceRotation(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

const std::vector<std::string> kOperatorSets = {
    "weights",   "means",    "eig",  "rxyz", "rank1", "means+eig", "means+rxyz", "weights+means+eig",
    "weights+means+rxyz", "eig+rxyz+rank1", "weights+means+eig+rxyz+rank1"};

bool UsesRxyz(const std::string& operators) { return operators.find("rxyz") != std::string::npos; }

}  // namespace

// ---------------------------------------------------------------------------
// Parsing and options

TEST_CASE("UpdateOperators parse names and print canonically", "[domain][update]") {
  const UpdateOperators ops = UpdateOperators::Parse(" rxyz + weights+means ");
  CHECK(ops.weights);
  CHECK(ops.means);
  CHECK(ops.rxyz);
  CHECK_FALSE(ops.eig);
  CHECK_FALSE(ops.rank1);
  CHECK(ops.ToString() == "weights+means+rxyz");
  CHECK(UpdateOperators::Parse("rank1+eig").ToString() == "eig+rank1");
  CHECK(UpdateOperators::Parse(ops.ToString()) == ops);

  CHECK_THAT(ThrownMessage([] { UpdateOperators::Parse("weights+foo"); }), Contains("'foo'"));
  CHECK_THAT(ThrownMessage([] { UpdateOperators::Parse("eig+eig"); }), Contains("'eig' appears twice"));
  CHECK_THAT(ThrownMessage([] { UpdateOperators::Parse("weights+"); }), Contains("empty operator"));
  CHECK_THAT(ThrownMessage([] { UpdateOperators::Parse("  "); }), Contains("no operator"));
  CHECK_THAT(ThrownMessage([] { UpdateOperators::Parse("Weights"); }), Contains("'Weights'"));
}

TEST_CASE("UpdateSpaceOptions::IsValid checks every field", "[domain][update]") {
  std::string error;
  CHECK(UpdateSpaceOptions{}.IsValid(&error));
  CHECK(UpdateSpaceOptions{}.IsValid(nullptr));

  const auto rejects = [](UpdateSpaceOptions options, const std::string& field) {
    std::string message;
    const bool valid = options.IsValid(&message);
    INFO(field << ": " << message);
    CHECK_FALSE(valid);
    CHECK_THAT(message, Contains(field));
    CHECK_FALSE(options.IsValid(nullptr));
  };
  UpdateSpaceOptions o;
  o.operators = UpdateOperators{};
  rejects(o, "operators");
  o = {};
  o.weight_bound = 0.0;
  rejects(o, "weight_bound");
  o = {};
  o.weight_floor = 0.0;
  rejects(o, "weight_floor");
  o = {};
  o.mean_bound = -0.05;
  rejects(o, "mean_bound");
  o = {};
  o.velocity_mean_bound = std::nan("");
  rejects(o, "velocity_mean_bound");
  o = {};
  o.sigma = 0.0;
  rejects(o, "sigma");
  o = Options("eig");
  o.sigma = 1.0;  // a factor 1 − σ = 0 would make Σ_s singular
  rejects(o, "sigma");
  o = Options("rank1");
  o.sigma = 1.5;
  rejects(o, "sigma");
  o = Options("rxyz");
  o.sigma = 4.0;
  rejects(o, "sigma");
  o = Options("rxyz");
  o.sigma = 1.5;  // angles above 1 rad are allowed for rotations
  CHECK(o.IsValid(&error));
  o = {};
  o.block = static_cast<CovarianceBlock>(7);
  rejects(o, "block");

  RandomEngine rng(1);
  UpdateSpaceOptions bad;
  bad.sigma = -1.0;
  CHECK_THAT(ThrownMessage([&] { UpdateSpace(RandomGmm(rng, 2, 3), bad); }),
             Contains("sigma must be finite and > 0, got -1"));
}

TEST_CASE("rxyz is rejected unless state_dim is 3", "[domain][update]") {
  RandomEngine rng(2);
  CHECK_THAT(ThrownMessage([&] { UpdateSpace(RandomGmm(rng, 2, 2), Options("means+rxyz")); }),
             Contains("rxyz needs state_dim 3") && Contains("got 2"));
  CHECK_NOTHROW(UpdateSpace(RandomGmm(rng, 2, 3), Options("means+rxyz")));
}

// ---------------------------------------------------------------------------
// Layout

TEST_CASE("names and bounds are laid out operator by operator", "[domain][update]") {
  RandomEngine rng(3);
  const UpdateSpace space(RandomGmm(rng, 2, 3), Options("weights+means"));
  const std::vector<std::string> expected = {"w0",    "w1",    "mu0.x", "mu0.y",
                                             "mu0.z", "mu1.x", "mu1.y", "mu1.z"};
  CHECK(space.names() == expected);
  REQUIRE(space.dimension() == 8);
  Eigen::VectorXd lower(8), upper(8);
  lower << -0.1, -0.1, -0.05, -0.05, -0.05, -0.05, -0.05, -0.05;
  upper = -lower;
  CHECK(space.lower() == lower);
  CHECK(space.upper() == upper);
  CHECK(space.Identity() == Eigen::VectorXd::Zero(8));

  UpdateSpaceOptions options = Options("means+eig+rxyz+rank1");
  options.means_include_velocity = true;
  options.velocity_mean_bound = 0.2;
  options.sigma = 0.25;
  const UpdateSpace full(RandomGmm(rng, 1, 3), options);
  const std::vector<std::string> full_names = {
      "mu0.x",    "mu0.y",     "mu0.z",    "mu0.vx",   "mu0.vy",   "mu0.vz",
      "eig0.0",   "eig0.1",    "eig0.2",   "rot0.roll", "rot0.pitch", "rot0.yaw",
      "rank1_0.0", "rank1_0.1", "rank1_0.2"};
  CHECK(full.names() == full_names);
  Eigen::VectorXd full_lower(15), full_upper(15), identity(15);
  full_lower << -0.05, -0.05, -0.05, -0.2, -0.2, -0.2, 0.75, 0.75, 0.75, -0.25, -0.25, -0.25, 0.75,
      0.75, 0.75;
  full_upper << 0.05, 0.05, 0.05, 0.2, 0.2, 0.2, 1.25, 1.25, 1.25, 0.25, 0.25, 0.25, 1.25, 1.25, 1.25;
  identity << 0, 0, 0, 0, 0, 0, 1, 1, 1, 0, 0, 0, 1, 1, 1;
  CHECK(full.lower() == full_lower);
  CHECK(full.upper() == full_upper);
  CHECK(full.Identity() == identity);

  const UpdateSpace planar(RandomGmm(rng, 2, 2), Options("means+eig"));
  const std::vector<std::string> planar_names = {"mu0.0",  "mu0.1",  "mu1.0",  "mu1.1",
                                                 "eig0.0", "eig0.1", "eig1.0", "eig1.1"};
  CHECK(planar.names() == planar_names);
}

TEST_CASE("dimension matches the paper's parameter counts", "[domain][update]") {
  RandomEngine rng(4);
  for (int k : {3, 5, 7}) {
    const Gmm gmm = RandomGmm(rng, k, 3);
    // 1 weight + 3 state-mean shifts + 3 covariance coordinates per component.
    CHECK(UpdateSpace(gmm, Options("weights+means+eig")).dimension() == 7 * k);
    CHECK(UpdateSpace(gmm, Options("weights+means+rxyz")).dimension() == 7 * k);
    CHECK(UpdateSpace(gmm, Options("weights")).dimension() == k);
    // The paper's maxima of 30 / 50 / 70 for K = 3 / 5 / 7 (10 per component)
    // are reached when the velocity part of the means is updated too.
    UpdateSpaceOptions with_velocity = Options("weights+means+eig");
    with_velocity.means_include_velocity = true;
    CHECK(UpdateSpace(gmm, with_velocity).dimension() == 10 * k);
  }
}

TEST_CASE("FromUnit and ToUnit are inverse maps of the box", "[domain][update]") {
  RandomEngine rng(5);
  const UpdateSpace space(RandomGmm(rng, 3, 3), Options("weights+means+eig+rxyz+rank1"));
  const int d = space.dimension();
  CHECK(space.FromUnit(Eigen::VectorXd::Zero(d)) == space.lower());
  CHECK((space.FromUnit(Eigen::VectorXd::Ones(d)) - space.upper()).cwiseAbs().maxCoeff() < 1e-15);
  CHECK((space.FromUnit(Eigen::VectorXd::Constant(d, 0.5)) - space.Identity()).cwiseAbs().maxCoeff() <
        1e-15);
  CHECK((0.5 * (space.lower() + space.upper()) - space.Identity()).cwiseAbs().maxCoeff() < 1e-15);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd unit = RandomUnit(rng, d);
    CHECK((space.ToUnit(space.FromUnit(unit)) - unit).cwiseAbs().maxCoeff() < 1e-14);
  }
  CHECK_THAT(ThrownMessage([&] { space.FromUnit(Eigen::VectorXd::Zero(d - 1)); }),
             Contains("length " + std::to_string(d - 1)));
  Eigen::VectorXd bad = Eigen::VectorXd::Constant(d, 0.5);
  bad(4) = std::numeric_limits<double>::infinity();
  CHECK_THAT(ThrownMessage([&] { space.FromUnit(bad); }), Contains(space.names()[4]));
  CHECK_THAT(ThrownMessage([&] { space.ToUnit(bad); }), Contains("not finite"));
}

// ---------------------------------------------------------------------------
// Identity and validity over random models

TEST_CASE("the identity update reproduces the base", "[domain][update]") {
  RandomEngine rng(6);
  for (const CovarianceBlock block : {CovarianceBlock::kState, CovarianceBlock::kCross}) {
    for (const std::string& operators : kOperatorSets) {
      for (int k : {1, 3, 5, 7}) {
        for (int n : {2, 3}) {
          if (UsesRxyz(operators) && n != 3) continue;
          INFO(operators << " K=" << k << " |S|=" << n << " cross=" << (block == CovarianceBlock::kCross));
          const Gmm base = RandomGmm(rng, k, n);
          const UpdateSpace space(base, Options(operators, block));
          const UpdateResult exact = space.Apply(space.Identity());
          REQUIRE(exact.valid());
          CHECK(*exact.gmm == base);
          const UpdateResult centre = space.Apply(space.FromUnit(Eigen::VectorXd::Constant(space.dimension(), 0.5)));
          REQUIRE(centre.valid());
          CHECK(MaxDifference(*centre.gmm, base) <= 1e-12);
          const UpdateResult midpoint = space.Apply(0.5 * (space.lower() + space.upper()));
          REQUIRE(midpoint.valid());
          CHECK(MaxDifference(*midpoint.gmm, base) <= 1e-12);
        }
      }
    }
  }
}

TEST_CASE("random updates keep every model valid for GMR or report why not", "[domain][update]") {
  RandomEngine rng(7);
  int applied = 0, invalid = 0, indefinite_joint = 0;
  for (const CovarianceBlock block : {CovarianceBlock::kState, CovarianceBlock::kCross}) {
    for (const std::string& operators : kOperatorSets) {
      for (int k : {1, 3, 5, 7}) {
        for (int n : {2, 3}) {
          if (UsesRxyz(operators) && n != 3) continue;
          const Gmm base = RandomGmm(rng, k, n);
          const UpdateSpace space(base, Options(operators, block));
          for (int trial = 0; trial < 16; ++trial) {
            const Eigen::VectorXd unit =
                trial < 8 ? RandomCorner(rng, space.dimension()) : RandomUnit(rng, space.dimension());
            const UpdateResult result = space.Apply(space.FromUnit(unit));
            ++applied;
            INFO(operators << " K=" << k << " |S|=" << n << " trial " << trial);
            if (!result.valid()) {
              ++invalid;
              // Only rank1 can break a block here (eig factors stay > 0, rotations are orthogonal).
              CHECK(operators.find("rank1") != std::string::npos);
              CHECK_THAT(result.invalid_reason, Contains("component "));
              continue;
            }
            const Gmm& gmm = *result.gmm;
            CHECK(result.invalid_reason.empty());
            CHECK((gmm.weights().array() >= 0.0).all());
            CHECK(std::abs(gmm.weights().sum() - 1.0) <= 1e-12);
            for (int c = 0; c < k; ++c) {
              const Eigen::MatrixXd state = gmm.StateCovariance(c);
              CHECK((state - state.transpose()).cwiseAbs().maxCoeff() == 0.0);
              CHECK(Eigen::LLT<Eigen::MatrixXd>(state).info() == Eigen::Success);
              if (block == CovarianceBlock::kCross) CHECK(state == base.StateCovariance(c));
              const Eigen::MatrixXd& joint = gmm.covariances()[c];
              CHECK(joint == joint.transpose());
            }
            const bool joint_pd = std::all_of(
                gmm.covariances().begin(), gmm.covariances().end(), [](const Eigen::MatrixXd& m) {
                  return Eigen::LLT<Eigen::MatrixXd>(m).info() == Eigen::Success;
                });
            CHECK(gmm.joint_positive_definite() == joint_pd);
            if (!joint_pd) ++indefinite_joint;
            CHECK_NOTHROW(Gmm(gmm.weights(), gmm.means(), gmm.covariances(), n,
                              CovarianceRequirement::kRegression));
          }
        }
      }
    }
  }
  CHECK(applied > 2000);
  // Both the clean and the kRegression path are exercised; rank1 failures are rare.
  CHECK(invalid < applied / 20);
  CHECK(indefinite_joint > 0);
}

// ---------------------------------------------------------------------------
// Weights

TEST_CASE("weights stay a distribution and the floor acts on negative weights", "[domain][update]") {
  RandomEngine rng(8);
  for (int k : {1, 3, 5, 7}) {
    const UpdateSpace space(RandomGmm(rng, k, 3), Options("weights"));
    for (int trial = 0; trial < 40; ++trial) {
      const Eigen::VectorXd unit = trial % 2 ? RandomCorner(rng, k) : RandomUnit(rng, k);
      const UpdateResult result = space.Apply(space.FromUnit(unit));
      REQUIRE(result.valid());
      CHECK((result.gmm->weights().array() > 0.0).all());
      CHECK(std::abs(result.gmm->weights().sum() - 1.0) <= 1e-12);
    }
  }

  // Hand example: 0.05 − 0.1 < 0 is floored at ε = 1e-4 before normalising.
  Eigen::VectorXd weights(3);
  weights << 0.55, 0.4, 0.05;
  std::vector<Eigen::VectorXd> means(3, Eigen::VectorXd::Zero(4));
  std::vector<Eigen::MatrixXd> covariances(3, Eigen::MatrixXd::Identity(4, 4));
  const UpdateSpace space(Gmm(weights, means, covariances, 2), Options("weights"));
  const UpdateResult floored = space.Apply(Eigen::Vector3d(0.0, 0.0, -0.1));
  REQUIRE(floored.valid());
  CHECK_THAT(floored.gmm->weights()(0), Catch::WithinRel(0.55 / 0.9501, 1e-14));
  CHECK_THAT(floored.gmm->weights()(1), Catch::WithinRel(0.4 / 0.9501, 1e-14));
  CHECK_THAT(floored.gmm->weights()(2), Catch::WithinRel(1e-4 / 0.9501, 1e-14));
  const UpdateResult shifted = space.Apply(Eigen::Vector3d(0.1, -0.1, 0.0));
  REQUIRE(shifted.valid());
  CHECK_THAT(shifted.gmm->weights()(0), Catch::WithinRel(0.65, 1e-14));
  CHECK_THAT(shifted.gmm->weights()(1), Catch::WithinRel(0.3, 1e-14));

  // A base weight already below ε is its own floor: pushing it down changes nothing.
  Eigen::VectorXd tiny(2);
  tiny << 1.0 - 5e-5, 5e-5;
  const UpdateSpace tiny_space(Gmm(tiny, {means[0], means[1]}, {covariances[0], covariances[1]}, 2),
                               Options("weights"));
  const UpdateResult unchanged = tiny_space.Apply(Eigen::Vector2d(0.0, -0.1));
  REQUIRE(unchanged.valid());
  CHECK_THAT(unchanged.gmm->weights()(1), Catch::WithinRel(5e-5, 1e-12));
  const UpdateResult raised = tiny_space.Apply(Eigen::Vector2d(-0.1, 0.1));
  REQUIRE(raised.valid());
  CHECK_THAT(raised.gmm->weights()(1), Catch::WithinRel((0.1 + 5e-5) / 1.0, 1e-12));
}

// ---------------------------------------------------------------------------
// Means

TEST_CASE("means shift the state part exactly, the velocity part only when enabled", "[domain][update]") {
  RandomEngine rng(9);
  for (const bool velocity : {false, true}) {
    const Gmm base = RandomGmm(rng, 3, 3);
    UpdateSpaceOptions options = Options("means");
    options.means_include_velocity = velocity;
    const UpdateSpace space(base, options);
    const int stride = velocity ? 6 : 3;
    REQUIRE(space.dimension() == 3 * stride);
    const Eigen::VectorXd x = space.FromUnit(RandomUnit(rng, space.dimension()));
    const UpdateResult result = space.Apply(x);
    REQUIRE(result.valid());
    for (int k = 0; k < 3; ++k) {
      for (int i = 0; i < 3; ++i) {
        CHECK(result.gmm->means()[k](i) == base.means()[k](i) + x(k * stride + i));
        const double expected_velocity =
            velocity ? base.means()[k](3 + i) + x(k * stride + 3 + i) : base.means()[k](3 + i);
        CHECK(result.gmm->means()[k](3 + i) == expected_velocity);
      }
      CHECK(result.gmm->covariances()[k] == base.covariances()[k]);
    }
    CHECK(result.gmm->weights() == base.weights());
  }
}

// ---------------------------------------------------------------------------
// eig

TEST_CASE("eig on the state block scales its eigenvalues", "[domain][update]") {
  // Hand example: Σ_s = [[2, 1], [1, 2]] has eigenvalues 1 (along (1, −1)) and 3
  // (along (1, 1)); factors (1.1, 0.9) give eigenvalues 1.1 and 2.7, i.e.
  // [[1.9, 0.8], [0.8, 1.9]].
  Eigen::Matrix2d state;
  state << 2, 1, 1, 2;
  const Gmm base = OneComponent(state, 0.1 * Eigen::Matrix2d::Identity(), Eigen::Matrix2d::Identity());
  const UpdateSpace space(base, Options("eig"));
  const UpdateResult result = space.Apply(Eigen::Vector2d(1.1, 0.9));
  REQUIRE(result.valid());
  Eigen::Matrix2d expected;
  expected << 1.9, 0.8, 0.8, 1.9;
  CHECK((result.gmm->StateCovariance(0) - expected).cwiseAbs().maxCoeff() < 1e-14);
  CHECK(result.gmm->CrossCovariance(0) == base.CrossCovariance(0));
  CHECK(result.gmm->VelocityCovariance(0) == base.VelocityCovariance(0));

  // Random models: eigenvalues of the result are the base's times u.
  RandomEngine rng(10);
  for (int n : {2, 3}) {
    for (int k : {1, 3, 5, 7}) {
      const Gmm random_base = RandomGmm(rng, k, n);
      const UpdateSpace random_space(random_base, Options("eig"));
      const Eigen::VectorXd x = random_space.FromUnit(RandomUnit(rng, random_space.dimension()));
      const UpdateResult updated = random_space.Apply(x);
      REQUIRE(updated.valid());
      for (int c = 0; c < k; ++c) {
        Eigen::VectorXd expected_values =
            SortedEigenvalues(random_base.StateCovariance(c)).cwiseProduct(x.segment(c * n, n));
        std::sort(expected_values.begin(), expected_values.end());
        const Eigen::VectorXd actual = SortedEigenvalues(updated.gmm->StateCovariance(c));
        CHECK((actual - expected_values).cwiseAbs().maxCoeff() <= 1e-12 * expected_values.maxCoeff());
      }
    }
  }
}

TEST_CASE("eig on the state block falls back to kRegression when the joint turns indefinite",
          "[domain][update]") {
  // Σ_s = I, Σ_ṡs = 0.97 I, Σ_ṡ = I: the Schur complement 1 − 0.9409 / u is
  // negative for u = 0.9 and positive for u = 1.1.
  const Eigen::Matrix3d identity = Eigen::Matrix3d::Identity();
  const Gmm base = OneComponent(identity, 0.97 * identity, identity);
  REQUIRE(base.joint_positive_definite());
  const UpdateSpace space(base, Options("eig"));
  const UpdateResult shrunk = space.Apply(Eigen::Vector3d::Constant(0.9));
  REQUIRE(shrunk.valid());
  CHECK_FALSE(shrunk.gmm->joint_positive_definite());
  CHECK((shrunk.gmm->StateCovariance(0) - 0.9 * identity).cwiseAbs().maxCoeff() < 1e-15);
  // GMR's regression matrix A = Σ_ṡs Σ_s⁻¹ changes from 0.97 I to 0.97 / 0.9 I.
  const Eigen::Matrix3d a =
      shrunk.gmm->CrossCovariance(0) * shrunk.gmm->StateCovariance(0).inverse();
  CHECK((a - (0.97 / 0.9) * identity).cwiseAbs().maxCoeff() < 1e-14);
  const UpdateResult grown = space.Apply(Eigen::Vector3d::Constant(1.1));
  REQUIRE(grown.valid());
  CHECK(grown.gmm->joint_positive_definite());
}

TEST_CASE("eig on the cross block scales its complex eigenvalues", "[domain][update]") {
  // Σ_ṡs = [[0.1, −0.2, 0], [0.2, 0.1, 0], [0, 0, 0.05]] has eigenvalues 0.05
  // (first by real part) and 0.1 ± 0.2i (a pair sharing the mean factor).
  Eigen::Matrix3d cross;
  cross << 0.1, -0.2, 0, 0.2, 0.1, 0, 0, 0, 0.05;
  const Eigen::Matrix3d identity = Eigen::Matrix3d::Identity();
  const Gmm base = OneComponent(identity, cross, identity);
  const UpdateSpace space(base, Options("eig", CovarianceBlock::kCross));
  const UpdateResult result = space.Apply(Eigen::Vector3d(1.1, 0.9, 1.05));
  REQUIRE(result.valid());
  const double pair = 0.5 * (0.9 + 1.05);
  Eigen::Matrix3d expected;
  expected << 0.1 * pair, -0.2 * pair, 0, 0.2 * pair, 0.1 * pair, 0, 0, 0, 0.05 * 1.1;
  CHECK((result.gmm->CrossCovariance(0) - expected).cwiseAbs().maxCoeff() < 1e-14);
  CHECK(result.gmm->covariances()[0].topRightCorner(3, 3) == result.gmm->CrossCovariance(0).transpose());
  CHECK(result.gmm->StateCovariance(0) == identity);
  CHECK(result.gmm->VelocityCovariance(0) == identity);
  // Only the mean of a pair's factors matters.
  const UpdateResult same = space.Apply(Eigen::Vector3d(1.1, pair, pair));
  REQUIRE(same.valid());
  CHECK(MaxDifference(*same.gmm, *result.gmm) < 1e-15);

  // Random cross blocks: the eigenvalues of the result are λ_i times the factor of i.
  RandomEngine rng(11);
  int complex_pairs = 0;
  for (int n : {2, 3}) {
    for (int k : {1, 3, 5, 7}) {
      const Gmm random_base = RandomGmm(rng, k, n);
      const UpdateSpace random_space(random_base, Options("eig", CovarianceBlock::kCross));
      const Eigen::VectorXd x = random_space.FromUnit(RandomUnit(rng, random_space.dimension()));
      const UpdateResult updated = random_space.Apply(x);
      REQUIRE(updated.valid());
      for (int c = 0; c < k; ++c) {
        const Eigen::VectorXcd before = Eigen::EigenSolver<Eigen::MatrixXd>(random_base.CrossCovariance(c)).eigenvalues();
        const Eigen::VectorXcd after_values =
            Eigen::EigenSolver<Eigen::MatrixXd>(updated.gmm->CrossCovariance(c)).eigenvalues();
        const std::vector<std::complex<double>> after(after_values.begin(), after_values.end());
        // Order the base eigenvalues as the operator does.
        std::vector<std::complex<double>> order(before.begin(), before.end());
        std::stable_sort(order.begin(), order.end(), [](auto a, auto b) {
          if (a.real() != b.real()) return a.real() < b.real();
          return a.imag() < b.imag();
        });
        const Eigen::VectorXd u = x.segment(c * n, n);
        for (int i = 0; i < n; ++i) {
          double factor = u(i);
          if (order[i].imag() != 0.0) {
            ++complex_pairs;
            for (int j = 0; j < n; ++j) {
              if (j != i && order[j] == std::conj(order[i])) factor = 0.5 * (u(i) + u(j));
            }
          }
          const std::complex<double> target = order[i] * factor;
          double nearest = 1e300;
          for (const auto& v : after) nearest = std::min(nearest, std::abs(v - target));
          CHECK(nearest <= 1e-10 * std::abs(order[i]) + 1e-15);
        }
      }
    }
  }
  CHECK(complex_pairs > 0);
}

TEST_CASE("eig on a defective cross block is invalid, the identity still valid", "[domain][update]") {
  // A Jordan block has a single eigenvector: Q Λ Q⁻¹ does not exist.
  Eigen::Matrix2d jordan;
  jordan << 0.1, 0.05, 0.0, 0.1;
  const Gmm base = OneComponent(Eigen::Matrix2d::Identity(), jordan, Eigen::Matrix2d::Identity());
  const UpdateSpace space(base, Options("means+eig", CovarianceBlock::kCross));
  const UpdateResult scaled = space.Apply(Eigen::Vector4d(0.0, 0.0, 0.9, 1.1));
  CHECK_FALSE(scaled.valid());
  CHECK_THAT(scaled.invalid_reason, Contains("component 0") && Contains("ill-conditioned"));
  const UpdateResult identity = space.Apply(space.Identity());
  REQUIRE(identity.valid());
  CHECK(*identity.gmm == base);
  const UpdateResult shift_only = space.Apply(Eigen::Vector4d(0.01, 0.0, 1.0, 1.0));
  REQUIRE(shift_only.valid());
  CHECK(shift_only.gmm->means()[0](0) == 0.01);
}

// ---------------------------------------------------------------------------
// rxyz

TEST_CASE("rxyz on the state block rotates the ellipsoid", "[domain][update]") {
  // Yaw only, diagonal Σ_s = diag(1, 4, 9): R Σ Rᵀ by hand.
  const Eigen::Matrix3d state = Eigen::Vector3d(1, 4, 9).asDiagonal();
  const Eigen::Matrix3d cross = 0.1 * Eigen::Matrix3d::Identity();
  const Gmm base = OneComponent(state, cross, 2.0 * Eigen::Matrix3d::Identity());
  const UpdateSpace space(base, Options("rxyz"));
  const double yaw = 0.1, c = std::cos(yaw), s = std::sin(yaw);
  const UpdateResult result = space.Apply(Eigen::Vector3d(0.0, 0.0, yaw));
  REQUIRE(result.valid());
  Eigen::Matrix3d expected;
  expected << c * c + 4 * s * s, -3 * c * s, 0, -3 * c * s, s * s + 4 * c * c, 0, 0, 0, 9;
  CHECK((result.gmm->StateCovariance(0) - expected).cwiseAbs().maxCoeff() < 1e-14);
  CHECK(result.gmm->CrossCovariance(0) == cross);

  // Random models: eigenvalues and determinant are preserved; the result is
  // R Σ Rᵀ for R = Rz(yaw) Ry(pitch) Rx(roll).
  RandomEngine rng(12);
  for (int k : {1, 3, 5, 7}) {
    const Gmm random_base = RandomGmm(rng, k, 3);
    const UpdateSpace random_space(random_base, Options("rxyz"));
    const Eigen::VectorXd x = random_space.FromUnit(RandomUnit(rng, random_space.dimension()));
    const UpdateResult updated = random_space.Apply(x);
    REQUIRE(updated.valid());
    for (int comp = 0; comp < k; ++comp) {
      const Eigen::MatrixXd before = random_base.StateCovariance(comp);
      const Eigen::MatrixXd after = updated.gmm->StateCovariance(comp);
      const double scale = before.cwiseAbs().maxCoeff();
      CHECK((SortedEigenvalues(after) - SortedEigenvalues(before)).cwiseAbs().maxCoeff() < 1e-14 * scale);
      CHECK_THAT(after.determinant(), Catch::WithinRel(before.determinant(), 1e-12));
      const Eigen::Matrix3d r = ReferenceRotation(x(3 * comp), x(3 * comp + 1), x(3 * comp + 2));
      CHECK((after - r * before * r.transpose()).cwiseAbs().maxCoeff() < 1e-15 * scale * 10);
    }
  }
}

TEST_CASE("rxyz on the cross block is R times the base block", "[domain][update]") {
  RandomEngine rng(13);
  for (int k : {1, 3, 5, 7}) {
    const Gmm base = RandomGmm(rng, k, 3);
    const UpdateSpace space(base, Options("rxyz", CovarianceBlock::kCross));
    const Eigen::VectorXd x = space.FromUnit(RandomCorner(rng, space.dimension()));
    const UpdateResult result = space.Apply(x);
    REQUIRE(result.valid());
    for (int c = 0; c < k; ++c) {
      const Eigen::Matrix3d r = ReferenceRotation(x(3 * c), x(3 * c + 1), x(3 * c + 2));
      const Eigen::MatrixXd expected = r * base.CrossCovariance(c);
      CHECK((result.gmm->CrossCovariance(c) - expected).cwiseAbs().maxCoeff() <
            1e-15 * 10 * base.CrossCovariance(c).cwiseAbs().maxCoeff());
      CHECK(result.gmm->covariances()[c].topRightCorner(3, 3) == result.gmm->CrossCovariance(c).transpose());
      CHECK(result.gmm->StateCovariance(c) == base.StateCovariance(c));
      CHECK(result.gmm->VelocityCovariance(c) == base.VelocityCovariance(c));
    }
  }
}

// ---------------------------------------------------------------------------
// rank1

TEST_CASE("rank1 follows the appendix and is the identity at u = 1", "[domain][update]") {
  // Cross block with rank-1 off-diagonal part [[0, 0.3], [0, 0]]: the printed
  // formula applies as is, diag + U_1 s_1 (V_1 ⊙ u)ᵀ scales entry (0, 1) by u_1.
  Eigen::Matrix2d cross;
  cross << 0.1, 0.3, 0.0, 0.2;
  const Gmm base = OneComponent(Eigen::Matrix2d::Identity(), cross, Eigen::Matrix2d::Identity());
  const UpdateSpace space(base, Options("rank1", CovarianceBlock::kCross));
  const UpdateResult result = space.Apply(Eigen::Vector2d(0.9, 1.1));
  REQUIRE(result.valid());
  Eigen::Matrix2d expected;
  expected << 0.1, 0.33, 0.0, 0.2;
  CHECK((result.gmm->CrossCovariance(0) - expected).cwiseAbs().maxCoeff() < 1e-15);

  // State block: the documented full form diag(Σ) + Σ_{i≥2} U_i s_i V_iᵀ +
  // U_1 s_1 (V_1 ⊙ u)ᵀ, symmetrised, rebuilt here from a fresh SVD.
  RandomEngine rng(14);
  for (int n : {2, 3}) {
    for (int k : {1, 3, 5, 7}) {
      const Gmm random_base = RandomGmm(rng, k, n);
      const UpdateSpace random_space(random_base, Options("rank1"));
      const UpdateResult identity = random_space.Apply(Eigen::VectorXd::Ones(random_space.dimension()));
      REQUIRE(identity.valid());
      CHECK(*identity.gmm == random_base);
      const Eigen::VectorXd x = random_space.FromUnit(RandomUnit(rng, random_space.dimension()));
      const UpdateResult updated = random_space.Apply(x);
      if (!updated.valid()) continue;
      for (int c = 0; c < k; ++c) {
        const Eigen::MatrixXd sigma = random_base.StateCovariance(c);
        Eigen::MatrixXd off = sigma;
        off.diagonal().setZero();
        const Eigen::JacobiSVD<Eigen::MatrixXd> svd(off, Eigen::ComputeFullU | Eigen::ComputeFullV);
        Eigen::MatrixXd rebuilt = sigma.diagonal().asDiagonal();
        for (int i = 1; i < n; ++i) {
          rebuilt += svd.singularValues()(i) * svd.matrixU().col(i) * svd.matrixV().col(i).transpose();
        }
        rebuilt += svd.singularValues()(0) * svd.matrixU().col(0) *
                   svd.matrixV().col(0).cwiseProduct(x.segment(c * n, n)).transpose();
        rebuilt = (0.5 * (rebuilt + rebuilt.transpose())).eval();
        CHECK((updated.gmm->StateCovariance(c) - rebuilt).cwiseAbs().maxCoeff() < 1e-12 * sigma.norm());
      }
    }
  }
}

TEST_CASE("rank1 that breaks a state block is reported invalid, not thrown", "[domain][update]") {
  // Strongly correlated Σ_s (eigenvalues 2.998, 0.001, 0.001); the leading
  // singular pair of Σ_s − diag(Σ_s) is 1.998 along (1, 1, 1)/√3, so u adds
  // 0.333·(1 wᵀ + w 1ᵀ) with w = u − 1. Uneven factors tilt the thin ellipsoid
  // beyond PD (smallest eigenvalue ≈ −0.002 for u = (0.9, 0.9, 1.1)); even
  // ones scale the off-diagonal part and keep it PD.
  Eigen::Matrix3d state = Eigen::Matrix3d::Constant(0.999);
  state.diagonal().setOnes();
  const Gmm base = OneComponent(state, Eigen::Matrix3d::Zero(), Eigen::Matrix3d::Identity());
  const UpdateSpace space(base, Options("means+rank1"));
  Eigen::VectorXd x(6);
  x << 0.01, 0.0, 0.0, 0.9, 0.9, 1.1;
  const UpdateResult result = space.Apply(x);
  CHECK_FALSE(result.valid());
  CHECK_FALSE(result.gmm.has_value());
  CHECK_THAT(result.invalid_reason, Contains("component 0") && Contains("not positive definite"));
  x.tail(3).setConstant(0.9);
  const UpdateResult even = space.Apply(x);
  REQUIRE(even.valid());
  CHECK_THAT(SortedEigenvalues(even.gmm->StateCovariance(0))(0), Catch::WithinRel(0.001, 1e-9));
}

// ---------------------------------------------------------------------------
// Combinations and non-accumulation

TEST_CASE("combined operators act as each operator alone on its own part", "[domain][update]") {
  RandomEngine rng(15);
  for (const CovarianceBlock block : {CovarianceBlock::kState, CovarianceBlock::kCross}) {
    const Gmm base = RandomGmm(rng, 5, 3);
    const UpdateSpace means_eig(base, Options("means+eig", block));
    const UpdateSpace means_only(base, Options("means", block));
    const UpdateSpace eig_only(base, Options("eig", block));
    const Eigen::VectorXd x = means_eig.FromUnit(RandomUnit(rng, means_eig.dimension()));
    const UpdateResult combined = means_eig.Apply(x);
    const UpdateResult m = means_only.Apply(x.head(15));
    const UpdateResult e = eig_only.Apply(x.tail(15));
    REQUIRE((combined.valid() && m.valid() && e.valid()));
    CHECK(combined.gmm->weights() == base.weights());
    CHECK(combined.gmm->means() == m.gmm->means());
    CHECK(combined.gmm->covariances() == e.gmm->covariances());

    const UpdateSpace wmr(base, Options("weights+means+rxyz", block));
    const Eigen::VectorXd y = wmr.FromUnit(RandomUnit(rng, wmr.dimension()));
    const UpdateResult all = wmr.Apply(y);
    const UpdateResult w = UpdateSpace(base, Options("weights", block)).Apply(y.head(5));
    const UpdateResult mu = means_only.Apply(y.segment(5, 15));
    const UpdateResult r = UpdateSpace(base, Options("rxyz", block)).Apply(y.tail(15));
    REQUIRE((all.valid() && w.valid() && mu.valid() && r.valid()));
    CHECK(all.gmm->weights() == w.gmm->weights());
    CHECK(all.gmm->means() == mu.gmm->means());
    CHECK(all.gmm->covariances() == r.gmm->covariances());
  }
}

TEST_CASE("covariance operators compose eig, then rxyz, on the state block", "[domain][update]") {
  RandomEngine rng(16);
  const Gmm base = RandomGmm(rng, 3, 3);
  const UpdateSpace both(base, Options("eig+rxyz"));
  const Eigen::VectorXd x = both.FromUnit(RandomUnit(rng, both.dimension()));
  const UpdateResult combined = both.Apply(x);
  const UpdateResult scaled = UpdateSpace(base, Options("eig")).Apply(x.head(9));
  REQUIRE((combined.valid() && scaled.valid()));
  for (int c = 0; c < 3; ++c) {
    const Eigen::Matrix3d r = ReferenceRotation(x(9 + 3 * c), x(10 + 3 * c), x(11 + 3 * c));
    const Eigen::MatrixXd expected = r * scaled.gmm->StateCovariance(c) * r.transpose();
    CHECK((combined.gmm->StateCovariance(c) - expected).cwiseAbs().maxCoeff() < 1e-14 * expected.norm());
  }
}

TEST_CASE("updates never accumulate", "[domain][update]") {
  RandomEngine rng(17);
  for (const CovarianceBlock block : {CovarianceBlock::kState, CovarianceBlock::kCross}) {
    const Gmm base = RandomGmm(rng, 3, 3);
    const UpdateSpace space(base, Options("weights+means+eig+rxyz+rank1", block));
    const Eigen::VectorXd a = space.FromUnit(RandomUnit(rng, space.dimension()));
    const Eigen::VectorXd b = space.FromUnit(RandomUnit(rng, space.dimension()));
    const UpdateResult b_alone = UpdateSpace(base, Options("weights+means+eig+rxyz+rank1", block)).Apply(b);
    const UpdateResult a_first = space.Apply(a);
    const UpdateResult b_after = space.Apply(b);
    REQUIRE((b_alone.valid() && a_first.valid() && b_after.valid()));
    CHECK(*b_after.gmm == *b_alone.gmm);
    CHECK(MaxDifference(*a_first.gmm, *b_after.gmm) > 1e-4);
    CHECK(space.base() == base);
  }
}

// ---------------------------------------------------------------------------
// Misuse

TEST_CASE("Apply rejects malformed updates naming the coordinate", "[domain][update]") {
  RandomEngine rng(18);
  const UpdateSpace space(RandomGmm(rng, 2, 3), Options("weights+means"));
  CHECK_THAT(ThrownMessage([&] { space.Apply(Eigen::VectorXd::Zero(3)); }),
             Contains("length 3") && Contains("expected 8"));
  Eigen::VectorXd x = Eigen::VectorXd::Zero(8);
  x(3) = std::nan("");
  CHECK_THAT(ThrownMessage([&] { space.Apply(x); }), Contains("mu0.y") && Contains("nan"));
  x(3) = 0.0;
  x(2) = 0.2;
  CHECK_THAT(ThrownMessage([&] { space.Apply(x); }),
             Contains("mu0.x") && Contains("0.2") && Contains("outside [-0.05"));
  x(2) = -0.1000001;
  x(0) = -0.1000001;
  CHECK_THAT(ThrownMessage([&] { space.Apply(x); }), Contains("w0"));

  // Rounding-level excursions are clamped onto the box.
  Eigen::VectorXd edge = space.lower();
  edge(0) -= 1e-14;
  const UpdateResult clamped = space.Apply(edge);
  const UpdateResult at_lower = space.Apply(space.lower());
  REQUIRE((clamped.valid() && at_lower.valid()));
  CHECK(*clamped.gmm == *at_lower.gmm);
}

}  // namespace boptgmm
