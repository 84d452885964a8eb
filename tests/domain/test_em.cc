#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <tuple>
#include <vector>

#include <Eigen/Cholesky>
#include <catch2/catch.hpp>

#include "boptgmm/domain/bits.h"
#include "boptgmm/domain/demonstration.h"
#include "boptgmm/domain/em.h"
#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/random.h"

namespace boptgmm {
namespace {

using Catch::Matchers::Contains;

constexpr double kPi = 3.14159265358979323846;

// Rows [s, ṡ] of a few demonstrations spiralling into the origin (3-D, 30 Hz),
// the shape of data EM sees in practice.
Eigen::MatrixXd SpiralRows(int demos, int samples, std::uint64_t seed) {
  RandomEngine rng(seed);
  std::vector<Demonstration> list;
  for (int d = 0; d < demos; ++d) {
    const Eigen::Vector3d start(0.15 + 0.15 * UniformUnit(rng), -0.1 + 0.2 * UniformUnit(rng),
                                0.1 + 0.1 * UniformUnit(rng));
    const double rate = 0.6 + 0.3 * UniformUnit(rng);
    const double turn = 1.0 + UniformUnit(rng);
    Demonstration demo;
    demo.times.resize(samples);
    demo.positions.resize(samples, 3);
    for (int t = 0; t < samples; ++t) {
      const double time = t / 30.0;
      const Eigen::Vector3d lateral(-std::sin(turn * time), std::cos(turn * time) - 1.0,
                                    0.5 * std::sin(2.0 * turn * time));
      Eigen::Vector3d p = std::exp(-rate * time) * (start + 0.04 * lateral);
      for (int i = 0; i < 3; ++i) p(i) += 0.0005 * StandardNormal(rng);
      demo.times(t) = time;
      demo.positions.row(t) = p.transpose();
    }
    list.push_back(demo);
  }
  return BuildTrainingRows(list, {.velocity_estimate = VelocityEstimate::kCentralDifference});
}

// Independent Gaussian samples with correlated columns, any dimension.
Eigen::MatrixXd CorrelatedRows(int n, int d, std::uint64_t seed) {
  RandomEngine rng(seed);
  Eigen::MatrixXd mixing = Eigen::MatrixXd::Identity(d, d);
  for (int i = 0; i < d; ++i) {
    for (int j = 0; j < i; ++j) mixing(i, j) = 0.5 * StandardNormal(rng);
  }
  Eigen::MatrixXd rows(n, d);
  for (int r = 0; r < n; ++r) {
    Eigen::VectorXd z(d);
    for (int i = 0; i < d; ++i) z(i) = StandardNormal(rng);
    rows.row(r) = (mixing * z).transpose() + Eigen::RowVectorXd::LinSpaced(d, 1.0, 3.0);
  }
  return rows;
}

// A log-likelihood trace as an Eigen vector, for BitEqual and Fnv1a.
Eigen::Map<const Eigen::VectorXd> AsVector(const std::vector<double>& values) {
  return {values.data(), static_cast<Eigen::Index>(values.size())};
}

double MeanLogDensity(const Gmm& gmm, const Eigen::MatrixXd& rows) {
  double total = 0.0;
  for (Eigen::Index r = 0; r < rows.rows(); ++r) total += gmm.LogDensity(rows.row(r).transpose());
  return total / static_cast<double>(rows.rows());
}

TEST_CASE("EmOptions::IsValid rejects each bad field", "[domain][em]") {
  std::string error;
  CHECK(EmOptions{}.IsValid(&error));
  CHECK(EmOptions{}.IsValid(nullptr));

  const auto rejects = [](const EmOptions& options, const std::string& field) {
    std::string why;
    const bool valid = options.IsValid(&why);
    INFO(field << ": " << why);
    CHECK_FALSE(valid);
    CHECK_THAT(why, Contains(field));
  };
  rejects(EmOptions{.num_components = 0}, "num_components");
  rejects(EmOptions{.max_iter = 0}, "max_iter");
  rejects(EmOptions{.tol = 0.0}, "tol");
  rejects(EmOptions{.tol = std::numeric_limits<double>::quiet_NaN()}, "tol");
  rejects(EmOptions{.reg_covar = -1e-9}, "reg_covar");
  rejects(EmOptions{.reg_covar = std::numeric_limits<double>::infinity()}, "reg_covar");
  rejects(EmOptions{.n_init = 0}, "n_init");
  rejects(EmOptions{.restart_selection = static_cast<RestartSelection>(7)}, "restart_selection");
  rejects(EmOptions{.acceleration = static_cast<EmAcceleration>(5)}, "acceleration");
  rejects(EmOptions{.kernels = static_cast<EmKernels>(9)}, "kernels");
  rejects(EmOptions{.race_iterations = 0}, "race_iterations");
  rejects(EmOptions{.race_survivors = 0}, "race_survivors");
  rejects(EmOptions{.race_survivors = -3}, "race_survivors");
  CHECK(EmOptions{.n_init = 20, .restart_selection = RestartSelection::kRace,
                  .race_iterations = 1, .race_survivors = 1}
            .IsValid(nullptr));
}

TEST_CASE("FitGmm validates its inputs", "[domain][em]") {
  RandomEngine rng(1);
  const Eigen::MatrixXd rows = CorrelatedRows(20, 4, 3);
  CHECK_THROWS_WITH(FitGmm(rows, 2, EmOptions{.n_init = 0}, rng), Contains("n_init"));
  CHECK_THROWS_WITH(FitGmm(rows, 3, EmOptions{}, rng), Contains("4 columns"));
  CHECK_THROWS_WITH(FitGmm(rows, 0, EmOptions{}, rng), Contains("state_dim"));
  CHECK_THROWS_WITH(FitGmm(rows.topRows(4), 2, EmOptions{.num_components = 5}, rng),
                    Contains("4 samples") && Contains("K = 5"));
  Eigen::MatrixXd bad = rows;
  bad(7, 2) = std::numeric_limits<double>::infinity();
  CHECK_THROWS_AS(FitGmm(bad, 2, EmOptions{}, rng), InvalidArgument);
  CHECK_THROWS_WITH(FitGmm(bad, 2, EmOptions{}, rng),
                    Contains("sample 7") && Contains("column 2"));
}

TEST_CASE("one component recovers the sample mean and covariance in every dimension",
          "[domain][em]") {
  // d = 2, 4, 6 run the unrolled kernels, d = 8 the general one.
  for (const int d : {2, 4, 6, 8}) {
    INFO("joint dimension " << d);
    const Eigen::MatrixXd rows = CorrelatedRows(51, d, 10 + d);
    RandomEngine rng(5);
    const EmResult fit = FitGmm(rows, d / 2, EmOptions{.num_components = 1}, rng);
    const Eigen::VectorXd mean = rows.colwise().mean().transpose();
    const Eigen::MatrixXd centred = rows.rowwise() - mean.transpose();
    const Eigen::MatrixXd covariance =
        centred.transpose() * centred / static_cast<double>(rows.rows()) +
        1e-6 * Eigen::MatrixXd::Identity(d, d);
    CHECK(fit.gmm.weights()(0) == 1.0);
    CHECK((fit.gmm.means()[0] - mean).norm() < 1e-13 * mean.norm());
    CHECK((fit.gmm.covariances()[0] - covariance).norm() < 1e-12 * covariance.norm());
    CHECK(fit.summary.converged);
    CHECK(fit.summary.iterations <= 2);
    CHECK(fit.summary.mean_log_likelihood ==
          Approx(MeanLogDensity(fit.gmm, rows)).epsilon(1e-12));
  }
}

TEST_CASE("piecewise-linear data: two equal components and an accurate regression",
          "[domain][em]") {
  // x = linspace(0, 2, 200); y = 3x + 1 on the first half, −3x + 7 on the second.
  RandomEngine noise(2024);
  Eigen::MatrixXd rows(200, 2);
  for (int i = 0; i < 200; ++i) {
    const double x = 2.0 * i / 199.0;
    rows(i, 0) = x;
    rows(i, 1) = (i < 100 ? 3.0 * x + 1.0 : -3.0 * x + 7.0) + 0.01 * StandardNormal(noise);
  }
  // Raw k-means splits the V top/bottom (y spans more than x) and EM stays in
  // that basin for about 4 in 5 seeds, as scikit-learn does; standardised
  // k-means with 5 restarts found the two arms for each of 100 seeds tried.
  RandomEngine rng(0);
  const EmResult fit = FitGmm(
      rows, 1, EmOptions{.num_components = 2, .n_init = 5, .standardise_init = true}, rng);
  const Gmm& gmm = fit.gmm;
  CHECK(fit.summary.converged);
  CHECK(gmm.weights()(0) == Approx(0.5).margin(0.02));
  CHECK(gmm.weights()(1) == Approx(0.5).margin(0.02));

  // GMR of y given x, written out for the 1-D case.
  double squared_error = 0.0;
  for (int i = 0; i < 200; ++i) {
    const double x = rows(i, 0);
    double normaliser = 0.0;
    double prediction = 0.0;
    for (int k = 0; k < 2; ++k) {
      const Eigen::MatrixXd& s = gmm.covariances()[k];
      const Eigen::VectorXd& m = gmm.means()[k];
      const double h = gmm.weights()(k) * std::exp(-0.5 * (x - m(0)) * (x - m(0)) / s(0, 0)) /
                       std::sqrt(2.0 * kPi * s(0, 0));
      normaliser += h;
      prediction += h * (m(1) + s(1, 0) / s(0, 0) * (x - m(0)));
    }
    const double error = prediction / normaliser - rows(i, 1);
    squared_error += error * error;
  }
  const double mse = squared_error / 200.0;
  INFO("GMR MSE " << mse);
  CHECK(mse < 0.01);
}

TEST_CASE("three clusters with one column scaled by 1e4 stay finite and separated",
          "[domain][em]") {
  const double centres[3][2] = {{0.0, 0.0}, {6.0, 6.0}, {12.0, 0.0}};
  RandomEngine noise(77);
  Eigen::MatrixXd rows(300, 2);
  for (int r = 0; r < 300; ++r) {
    const int c = r % 3;
    rows(r, 0) = centres[c][0] + 0.5 * StandardNormal(noise);
    rows(r, 1) = (centres[c][1] + 0.5 * StandardNormal(noise)) * 1e4;
  }
  // With raw k-means the scaled column decides every cluster boundary; EM
  // must still stay finite.
  RandomEngine raw_rng(3);
  const EmResult raw = FitGmm(rows, 1, EmOptions{.num_components = 3}, raw_rng);
  CHECK(std::isfinite(raw.summary.mean_log_likelihood));
  for (int k = 0; k < 3; ++k) {
    CHECK(raw.gmm.means()[k].allFinite());
    CHECK(raw.gmm.covariances()[k].allFinite());
  }
  // Standardised k-means finds the three clusters.
  RandomEngine rng(3);
  const EmResult fit =
      FitGmm(rows, 1, EmOptions{.num_components = 3, .standardise_init = true}, rng);
  REQUIRE(std::isfinite(fit.summary.mean_log_likelihood));
  CHECK(fit.summary.mean_log_likelihood > raw.summary.mean_log_likelihood);
  std::vector<int> order{0, 1, 2};
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return fit.gmm.means()[a](0) < fit.gmm.means()[b](0); });
  for (int c = 0; c < 3; ++c) {
    const int k = order[c];
    INFO("cluster " << c << " -> component " << k);
    const Eigen::VectorXd& m = fit.gmm.means()[k];
    REQUIRE(m.allFinite());
    REQUIRE(fit.gmm.covariances()[k].allFinite());
    CHECK(m(0) == Approx(centres[c][0]).margin(0.25));
    CHECK(m(1) == Approx(centres[c][1] * 1e4).margin(0.25e4));
    CHECK(fit.gmm.weights()(k) == Approx(1.0 / 3.0).margin(0.02));
    // Well separated: every other mean is > 5 of this component's σ away in x.
    const double sigma_x = std::sqrt(fit.gmm.covariances()[k](0, 0));
    for (int other = 0; other < 3; ++other) {
      if (other != k) CHECK(std::abs(fit.gmm.means()[other](0) - m(0)) > 5.0 * sigma_x);
    }
  }
}

TEST_CASE("a fitted density integrates to 1 over a 201 x 201 grid", "[domain][em]") {
  // Two broad clusters in [−100, 100]²; unit grid spacing is fine for σ ≥ 5.
  RandomEngine noise(11);
  Eigen::MatrixXd rows(400, 2);
  for (int r = 0; r < 400; ++r) {
    const double side = r % 2 == 0 ? -25.0 : 30.0;
    rows(r, 0) = side + 8.0 * StandardNormal(noise);
    rows(r, 1) = -0.5 * side + 10.0 * StandardNormal(noise);
  }
  RandomEngine rng(4);
  const Gmm gmm = FitGmm(rows, 1, EmOptions{.num_components = 2}, rng).gmm;
  double integral = 0.0;
  for (int i = -100; i <= 100; ++i) {
    for (int j = -100; j <= 100; ++j) {
      integral += std::exp(gmm.LogDensity((Eigen::VectorXd(2) << i, j).finished()));
    }
  }
  CHECK(integral == Approx(1.0).margin(0.01));
}

TEST_CASE("the EM log-likelihood never decreases", "[domain][em]") {
  // Exact EM (reg_covar = 0) on the spiral, whose position noise variance
  // (2.5e-7 m²) is below the default reg_covar; default reg_covar on data of
  // unit scale, where it is negligible. (With reg_covar comparable to a
  // component's variance the M-step is no longer an exact maximiser and the
  // log-likelihood may drift down by a tiny amount near convergence.)
  const Eigen::MatrixXd spiral = SpiralRows(6, 80, 8);
  const Eigen::MatrixXd wide = CorrelatedRows(300, 8, 9);
  struct Case {
    const Eigen::MatrixXd* rows;
    int state_dim;
    int k;
    double reg_covar;
  };
  for (const Case& c : {Case{&spiral, 3, 5, 0.0}, Case{&spiral, 3, 7, 0.0},
                        Case{&wide, 4, 3, 1e-6}, Case{&wide, 4, 6, 1e-6}}) {
    INFO("state_dim " << c.state_dim << ", K = " << c.k << ", reg_covar " << c.reg_covar);
    RandomEngine rng(21);
    const EmResult fit = FitGmm(
        *c.rows, c.state_dim,
        EmOptions{.num_components = c.k, .max_iter = 300, .tol = 1e-10, .reg_covar = c.reg_covar},
        rng);
    const std::vector<double>& trace = fit.summary.log_likelihood_trace;
    REQUIRE(trace.size() == static_cast<std::size_t>(fit.summary.iterations) + 1);
    REQUIRE(trace.size() > 10);
    for (std::size_t i = 1; i < trace.size(); ++i) {
      INFO("iteration " << i << ": " << trace[i - 1] << " -> " << trace[i]);
      CHECK(trace[i] >= trace[i - 1] - 1e-9 * std::max(1.0, std::abs(trace[i - 1])));
    }
    CHECK(trace.back() > trace.front());
    CHECK(fit.summary.mean_log_likelihood == trace.back());
    // The reported value is the returned model's own log-likelihood.
    CHECK(fit.summary.mean_log_likelihood ==
          Approx(MeanLogDensity(fit.gmm, *c.rows)).epsilon(1e-10));
  }
}

TEST_CASE("the summary reports BIC, AIC and a readable report", "[domain][em]") {
  const Eigen::MatrixXd rows = SpiralRows(4, 60, 5);
  RandomEngine rng(6);
  const EmResult fit = FitGmm(rows, 3, EmOptions{.num_components = 4, .n_init = 3}, rng);
  const double n = static_cast<double>(rows.rows());
  const double p = 4 * 21 + 4 * 6 + 3;  // K·d(d+1)/2 + K·d + K − 1 with d = 6
  CHECK(fit.summary.bic ==
        Approx(-2.0 * n * fit.summary.mean_log_likelihood + p * std::log(n)).epsilon(1e-14));
  CHECK(fit.summary.aic ==
        Approx(-2.0 * n * fit.summary.mean_log_likelihood + 2.0 * p).epsilon(1e-14));
  CHECK(fit.summary.best_init >= 0);
  CHECK(fit.summary.best_init < 3);
  const std::string report = fit.summary.Report();
  CHECK_THAT(report, Contains("converged") && Contains("BIC") && Contains("AIC") &&
                         Contains("mean log-likelihood"));
  CHECK(fit.gmm.weights().sum() == Approx(1.0).epsilon(1e-14));
}

TEST_CASE("degenerate data fail clearly without regularisation and fit with it",
          "[domain][em]") {
  // 5 copies of one point and 5 of another. The joint dimension must be even
  // ([s, ṡ]), so this uses 6-D where the reference case used 5-D.
  Eigen::MatrixXd rows(10, 6);
  const Eigen::RowVectorXd a = Eigen::RowVectorXd::LinSpaced(6, 0.1, 0.6);
  for (int r = 0; r < 10; ++r) rows.row(r) = r < 5 ? a : (a.array() + 1.0).matrix();

  RandomEngine rng(0);
  const EmOptions none{.num_components = 10, .reg_covar = 0.0};
  CHECK_THROWS_AS(FitGmm(rows, 3, none, rng), NumericalError);
  CHECK_THROWS_WITH(FitGmm(rows, 3, none, rng),
                    Contains("component") && Contains("not positive definite") &&
                        Contains("Raise reg_covar or lower K"));

  RandomEngine again(0);
  const EmResult fit = FitGmm(rows, 3, EmOptions{.num_components = 10, .reg_covar = 1e-6}, again);
  CHECK(std::isfinite(fit.summary.mean_log_likelihood));
  CHECK(fit.summary.converged);
  // Two components carry the two points; the others are left with (almost) nothing.
  Eigen::VectorXd weights = fit.gmm.weights();
  std::sort(weights.data(), weights.data() + weights.size());
  CHECK(weights(9) == Approx(0.5).margin(1e-9));
  CHECK(weights(8) == Approx(0.5).margin(1e-9));
  CHECK(weights.head(8).sum() < 1e-9);
  // Each point is explained by a tight Gaussian of variance reg_covar.
  const double expected = -0.5 * 6.0 * std::log(2.0 * kPi * 1e-6) + std::log(0.5);
  CHECK(fit.summary.mean_log_likelihood == Approx(expected).epsilon(1e-6));
}

TEST_CASE("EM is deterministic for a given engine state", "[domain][em]") {
  const Eigen::MatrixXd rows = SpiralRows(6, 80, 12);
  const EmOptions options{.num_components = 5, .n_init = 3};
  RandomEngine first(42);
  RandomEngine second(42);
  const EmResult a = FitGmm(rows, 3, options, first);
  const EmResult b = FitGmm(rows, 3, options, second);
  CHECK(BitEqual(a.gmm, b.gmm));
  CHECK(BitEqual(AsVector(a.summary.log_likelihood_trace),
                 AsVector(b.summary.log_likelihood_trace)));
  CHECK(a.summary.best_init == b.summary.best_init);
  CHECK(first == second);

  RandomEngine other(43);
  const EmResult c = FitGmm(rows, 3, options, other);
  CHECK_FALSE(BitEqual(a.gmm, c.gmm));
}

TEST_CASE("n_init restarts keep the best log-likelihood and use one engine draw",
          "[domain][em]") {
  const Eigen::MatrixXd rows = SpiralRows(8, 100, 13);
  RandomEngine single_engine(9);
  RandomEngine multi_engine(9);
  const EmResult single = FitGmm(rows, 3, EmOptions{.num_components = 7}, single_engine);
  const EmResult multi =
      FitGmm(rows, 3, EmOptions{.num_components = 7, .n_init = 12}, multi_engine);
  // Restart 0 is the same in both (same base draw, stream 0).
  CHECK(multi.summary.mean_log_likelihood >= single.summary.mean_log_likelihood);
  if (multi.summary.best_init == 0) {
    CHECK(BitEqual(multi.gmm, single.gmm));
  } else {
    CHECK(multi.summary.mean_log_likelihood > single.summary.mean_log_likelihood);
  }
  // Both consumed exactly one draw, whatever n_init.
  RandomEngine reference(9);
  reference.discard(1);
  CHECK(single_engine == reference);
  CHECK(multi_engine == reference);
}

// Largest absolute difference between two Gmms with components in the same order.
double GmmDistance(const Gmm& a, const Gmm& b) {
  double distance = (a.weights() - b.weights()).cwiseAbs().maxCoeff();
  for (std::size_t k = 0; k < a.means().size(); ++k) {
    distance = std::max(distance, (a.means()[k] - b.means()[k]).cwiseAbs().maxCoeff());
    distance =
        std::max(distance, (a.covariances()[k] - b.covariances()[k]).cwiseAbs().maxCoeff());
  }
  return distance;
}

TEST_CASE("racing restarts with every restart surviving equals exhaustive bit for bit",
          "[domain][em]") {
  // With SQUAREM the pause also falls inside a cycle (3 is not a multiple
  // of its 3 entries once extrapolations are rejected or undone).
  const Eigen::MatrixXd rows = SpiralRows(6, 80, 21);
  for (const auto& [survivors, acceleration, burn_in] :
       {std::tuple{4, EmAcceleration::kNone, 3}, std::tuple{9, EmAcceleration::kNone, 3},
        std::tuple{4, EmAcceleration::kSquarem, 3}, std::tuple{4, EmAcceleration::kSquarem, 4},
        std::tuple{4, EmAcceleration::kSquarem, 5}}) {
    RandomEngine exhaustive_engine(5);
    RandomEngine race_engine(5);
    const EmResult exhaustive = FitGmm(
        rows, 3,
        EmOptions{.num_components = 5, .n_init = 4, .acceleration = acceleration,
                  .restart_selection = RestartSelection::kExhaustive},
        exhaustive_engine);
    const EmResult race = FitGmm(rows, 3,
                                 EmOptions{.num_components = 5,
                                           .n_init = 4,
                                           .acceleration = acceleration,
                                           .restart_selection = RestartSelection::kRace,
                                           .race_iterations = burn_in,
                                           .race_survivors = survivors},
                                 race_engine);
    INFO("survivors " << survivors << ", SQUAREM "
                      << (acceleration == EmAcceleration::kSquarem) << ", burn-in " << burn_in);
    CHECK(BitEqual(race.gmm, exhaustive.gmm));
    CHECK(BitEqual(AsVector(race.summary.log_likelihood_trace),
                   AsVector(exhaustive.summary.log_likelihood_trace)));
    CHECK(race.summary.best_init == exhaustive.summary.best_init);
    CHECK(race.summary.iterations == exhaustive.summary.iterations);
    CHECK(race.summary.iterations > burn_in);  // the winner was paused and resumed
    CHECK(race_engine == exhaustive_engine);
  }
}

TEST_CASE("racing finds the same optimum and winner when every restart reaches it",
          "[domain][em]") {
  // Three blobs 100 standard deviations apart: every k-means++ start finds
  // them, responsibilities are exactly 0 or 1, so all restarts end on the same
  // fit (up to the order of components) with equal log-likelihoods.
  RandomEngine data_rng(3);
  Eigen::MatrixXd rows(300, 2);
  const double centres[3][2] = {{0.0, 0.0}, {100.0, 0.0}, {0.0, 100.0}};
  for (int r = 0; r < 300; ++r) {
    for (int c = 0; c < 2; ++c) rows(r, c) = centres[r % 3][c] + StandardNormal(data_rng);
  }
  RandomEngine exhaustive_engine(11);
  RandomEngine race_engine(11);
  const EmResult exhaustive = FitGmm(
      rows, 1,
      EmOptions{.num_components = 3, .n_init = 8,
                .restart_selection = RestartSelection::kExhaustive},
      exhaustive_engine);
  const EmResult race = FitGmm(rows, 1,
                               EmOptions{.num_components = 3,
                                         .n_init = 8,
                                         .restart_selection = RestartSelection::kRace,
                                         .race_iterations = 1,
                                         .race_survivors = 2},
                               race_engine);
  CHECK(race.summary.best_init == exhaustive.summary.best_init);
  CHECK(GmmDistance(race.gmm, exhaustive.gmm) <= 1e-9);
  CHECK(race.summary.mean_log_likelihood ==
        Approx(exhaustive.summary.mean_log_likelihood).margin(1e-12));
  CHECK(race.summary.converged);
  for (int k = 0; k < 3; ++k) CHECK(race.gmm.weights()(k) == Approx(1.0 / 3.0).margin(1e-12));
  CHECK(race_engine == exhaustive_engine);
  // Every k-means start finds the same partition, numbered the same way, so
  // EM runs once and the first restart wins.
  CHECK(exhaustive.summary.distinct_initialisations == 1);
  CHECK(exhaustive.summary.best_init == 0);
}

bool AllPositiveDefinite(const Gmm& gmm) {
  for (const Eigen::MatrixXd& sigma : gmm.covariances()) {
    Eigen::LLT<Eigen::MatrixXd> llt(sigma);
    if (llt.info() != Eigen::Success) return false;
  }
  return true;
}

TEST_CASE("SQUAREM and plain EM converge to the same optimum, SQUAREM in fewer E-steps",
          "[domain][em][squarem]") {
  const Eigen::MatrixXd rows = SpiralRows(6, 80, 8);
  for (const int k : {3, 5}) {
    INFO("K = " << k);
    const auto fit = [&](EmAcceleration acceleration) {
      RandomEngine rng(21);
      return FitGmm(rows, 3,
                    EmOptions{.num_components = k,
                              .max_iter = 5000,
                              .tol = 1e-12,
                              .acceleration = acceleration},
                    rng);
    };
    const EmResult plain = fit(EmAcceleration::kNone);
    const EmResult squarem = fit(EmAcceleration::kSquarem);
    REQUIRE(plain.summary.converged);
    REQUIRE(squarem.summary.converged);
    CHECK(plain.summary.extrapolations == 0);
    CHECK(squarem.summary.extrapolations > 0);
    CHECK(squarem.summary.mean_log_likelihood ==
          Approx(plain.summary.mean_log_likelihood).margin(1e-6));
    // E-steps: one per iteration, plus one per rejected extrapolation.
    const int squarem_e_steps =
        squarem.summary.iterations + squarem.summary.extrapolations_rejected;
    INFO("plain " << plain.summary.iterations << " iterations, SQUAREM " << squarem_e_steps
                  << " E-steps");
    CHECK(squarem_e_steps < plain.summary.iterations);
  }
}

TEST_CASE("SQUAREM never lowers the log-likelihood and shortens steps that break positive "
          "definiteness",
          "[domain][em][squarem]") {
  // Exact EM (reg_covar = 0): every EM step and every kept extrapolation
  // must raise the log-likelihood. The spiral's thin components make long
  // extrapolated steps overshoot some covariance to indefinite.
  int covariance_cuts = 0;
  for (const std::uint64_t seed : {1, 2, 4}) {
    const Eigen::MatrixXd rows = SpiralRows(6, 80, seed);
    for (const int k : {3, 5, 7}) {
      INFO("data seed " << seed << ", K = " << k);
      RandomEngine rng(seed);
      const EmResult fit = FitGmm(rows, 3,
                                  EmOptions{.num_components = k,
                                            .max_iter = 300,
                                            .tol = 1e-10,
                                            .reg_covar = 0.0,
                                            .acceleration = EmAcceleration::kSquarem},
                                  rng);
      const std::vector<double>& trace = fit.summary.log_likelihood_trace;
      REQUIRE(trace.size() == static_cast<std::size_t>(fit.summary.iterations) + 1);
      CHECK(fit.summary.extrapolations > 0);
      for (std::size_t i = 1; i < trace.size(); ++i) {
        INFO("iteration " << i << ": " << trace[i - 1] << " -> " << trace[i]);
        CHECK(trace[i] >= trace[i - 1] - 1e-12 * std::abs(trace[i - 1]));
      }
      CHECK(AllPositiveDefinite(fit.gmm));
      CHECK(fit.summary.mean_log_likelihood ==
            Approx(MeanLogDensity(fit.gmm, rows)).epsilon(1e-10));
      covariance_cuts += fit.summary.step_cuts_covariance;
    }
  }
  // The fallback was exercised (measured: 44 shortened steps in total).
  CHECK(covariance_cuts >= 10);
}

TEST_CASE("every compilation of the inner loops gives the same bits", "[domain][em]") {
  struct Case {
    Eigen::MatrixXd rows;
    int state_dim;
    int k;
  };
  // d = 6 and 2 run unrolled kernels, d = 8 the general one; 203 rows leave
  // a partly padded last tile.
  const std::vector<Case> cases{{SpiralRows(6, 80, 12), 3, 5},
                                {CorrelatedRows(203, 2, 4), 1, 3},
                                {CorrelatedRows(203, 8, 9), 4, 3}};
  for (std::size_t c = 0; c < cases.size(); ++c) {
    INFO("case " << c);
    for (const EmAcceleration acceleration : {EmAcceleration::kNone, EmAcceleration::kSquarem}) {
      INFO("SQUAREM " << (acceleration == EmAcceleration::kSquarem));
      const auto fit = [&](EmKernels kernels) {
        RandomEngine rng(42);
        return FitGmm(cases[c].rows, cases[c].state_dim,
                      EmOptions{.num_components = cases[c].k,
                                .n_init = 3,
                                .acceleration = acceleration,
                                .kernels = kernels},
                      rng);
      };
      const EmResult automatic = fit(EmKernels::kAuto);
      for (const EmKernels kernels : {EmKernels::kBaseline, EmKernels::kAvx2}) {
        const EmResult other = fit(kernels);
        CHECK(BitEqual(other.gmm, automatic.gmm));
        CHECK(BitEqual(AsVector(other.summary.log_likelihood_trace),
                       AsVector(automatic.summary.log_likelihood_trace)));
        CHECK(other.summary.best_init == automatic.summary.best_init);
      }
    }
  }
}

TEST_CASE("fits keep the bits they had before EM was split into files", "[domain][em]") {
  // FNV-1a of the fitted parameters, the log-likelihood trace and the
  // iteration counts, recorded with the single-file em.cc (commit 68ca95e)
  // for every kernel. A change here changes every stored base policy: it must
  // be deliberate, and the docs must say so.
  struct Case {
    int n;
    int d;
    int k;
    int n_init;
    EmAcceleration acceleration;
    RestartSelection selection;
    const char* fingerprint;
  };
  // d = 2 and 6 run the unrolled kernels, d = 8 the general one; 203 rows
  // leave a partly padded last tile, 400 do not.
  const std::vector<Case> cases{
      {203, 2, 3, 1, EmAcceleration::kNone, RestartSelection::kExhaustive, "f8686a8149ea0c79"},
      {400, 6, 5, 4, EmAcceleration::kNone, RestartSelection::kExhaustive, "a1f4b4c3a312c757"},
      {400, 6, 5, 4, EmAcceleration::kSquarem, RestartSelection::kExhaustive, "930e0603a7685977"},
      {400, 6, 7, 6, EmAcceleration::kNone, RestartSelection::kRace, "79ca74fb7e75a97e"},
      {203, 8, 3, 3, EmAcceleration::kSquarem, RestartSelection::kRace, "5d5cca9bbbadfb56"},
  };
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const Case& test = cases[c];
    const Eigen::MatrixXd rows = CorrelatedRows(test.n, test.d, 30 + c);
    for (const EmKernels kernels : {EmKernels::kAuto, EmKernels::kBaseline, EmKernels::kAvx2}) {
      INFO("case " << c << ", kernels " << static_cast<int>(kernels));
      RandomEngine rng(7 + c);
      const EmResult fit = FitGmm(rows, test.d / 2,
                                  EmOptions{.num_components = test.k,
                                            .n_init = test.n_init,
                                            .acceleration = test.acceleration,
                                            .kernels = kernels,
                                            .restart_selection = test.selection,
                                            .race_iterations = 3,
                                            .race_survivors = 2},
                                  rng);
      Fnv1a hash;
      hash.Add(fit.gmm).Add(AsVector(fit.summary.log_likelihood_trace));
      const int counts[] = {fit.summary.iterations, fit.summary.best_init,
                            fit.summary.extrapolations, fit.summary.distinct_initialisations};
      hash.Add(counts, sizeof counts);
      CHECK(hash.Hex() == test.fingerprint);
    }
  }
}

}  // namespace
}  // namespace boptgmm
