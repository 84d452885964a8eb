#include <cmath>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>
#include <Eigen/Core>

#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/optimizer/acquisition.h"

namespace boptgmm {
namespace {

using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST_CASE("EncodeCostsLogScaled matches a hand-computed example", "[domain][acquisition]") {
  // Sorted costs 0, 10, ..., 100 (n = 11): numpy's 5th percentile sits at
  // position 0.05·10 = 0.5, halfway between 0 and 10, so p5 = 5 and
  // m0 = 2·0 − 5 − 1e-10; y' = ln((y + 5 + 1e-10) / (105 + 1e-10)).
  Eigen::VectorXd costs(11);
  costs << 10, 0, 20, 40, 30, 50, 100, 60, 70, 80, 90;
  const Eigen::VectorXd encoded = EncodeCostsLogScaled(costs);
  REQUIRE(encoded.size() == 11);
  CHECK_THAT(encoded(1), WithinAbs(-3.0445224377043756, 1e-14));  // y = 0
  CHECK_THAT(encoded(5), WithinAbs(-0.6466271649241866, 1e-14));  // y = 50
  CHECK(encoded(6) == 0.0);                                        // y = y_max
  for (int i = 0; i < 11; ++i) {
    CHECK_THAT(encoded(i), WithinAbs(std::log((costs(i) + 5.0 + 1e-10) / (105.0 + 1e-10)), 1e-14));
  }

  // n = 4: position 0.15 between 0 and 4 gives p5 = 0.6.
  Eigen::VectorXd four(4);
  four << 8, 100, 0, 4;
  const Eigen::VectorXd e4 = EncodeCostsLogScaled(four);
  CHECK_THAT(e4(2), WithinAbs(-5.121977881265957, 1e-13));  // ln(0.6 / 100.6)
  CHECK_THAT(e4(0), WithinAbs(-2.4593900543955427, 1e-13));  // ln(8.6 / 100.6)
  CHECK(e4(1) == 0.0);
}

TEST_CASE("EncodeCostsLogScaled handles equal and large costs", "[domain][acquisition]") {
  // All equal: every cost encodes to 0.
  CHECK(EncodeCostsLogScaled(Eigen::VectorXd::Constant(5, 37.5)) == Eigen::VectorXd::Zero(5));
  CHECK(EncodeCostsLogScaled(Eigen::VectorXd::Constant(1, -2.0)) == Eigen::VectorXd::Zero(1));
  CHECK(EncodeCostsLogScaled(Eigen::VectorXd::Constant(3, 1e12)) == Eigen::VectorXd::Zero(3));

  // p5 = y_min = 1e7: the 1e-10 offset would vanish in 2·y_min − p5 − 1e-10
  // (ulp(1e7) ≈ 1.9e-9) and give ln 0; here it stays ln(1e-10 / 1e7).
  Eigen::VectorXd large(3);
  large << 1e7, 1e7, 2e7;
  const Eigen::VectorXd e = EncodeCostsLogScaled(large);
  CHECK_THAT(e(0), WithinAbs(-39.14394658089878, 1e-12));
  CHECK(e(2) == 0.0);

  // The paper's costs 100·(1 − success rate) keep their order.
  Eigen::VectorXd paper(6);
  paper << 100, 87.5, 100, 62.5, 0, 25;
  const Eigen::VectorXd ep = EncodeCostsLogScaled(paper);
  CHECK(ep(4) < ep(5));
  CHECK(ep(5) < ep(3));
  CHECK(ep(3) < ep(1));
  CHECK(ep(1) < ep(0));
  CHECK(ep(0) == ep(2));
  CHECK(ep.maxCoeff() == 0.0);
}

TEST_CASE("EncodeCostsLogScaled rejects empty and non-finite costs", "[domain][acquisition]") {
  CHECK_THROWS_AS(EncodeCostsLogScaled(Eigen::VectorXd(0)), InvalidArgument);
  Eigen::VectorXd costs(3);
  costs << 1.0, kNaN, 2.0;
  CHECK_THROWS_AS(EncodeCostsLogScaled(costs), InvalidArgument);
  costs(1) = kInf;
  CHECK_THROWS_AS(EncodeCostsLogScaled(costs), InvalidArgument);
}

TEST_CASE("ExpectedImprovementLog matches closed-form cases", "[domain][acquisition]") {
  // μ = η: v = 0, EI = e^η (Φ(0) − e^(σ²/2) Φ(−σ)). For σ = 1, by hand:
  // Φ(−1) = 0.15865525393145707, e^0.5 Φ(−1) = 0.26157829186512344,
  // EI / e^η = 0.5 − 0.26157829186512344 = 0.23842170813487656.
  CHECK_THAT(ExpectedImprovementLog(0.0, 0.0, 1.0), WithinRel(0.23842170813487656, 1e-14));
  CHECK_THAT(ExpectedImprovementLog(-2.0, -2.0, 1.0),
             WithinRel(std::exp(-2.0) * 0.23842170813487656, 1e-14));

  // σ → 0: EI → (e^η − e^μ)⁺.
  CHECK_THAT(ExpectedImprovementLog(0.0, -1.0, 1e-9), WithinRel(1.0 - std::exp(-1.0), 1e-8));
  CHECK_THAT(ExpectedImprovementLog(-3.0, -3.5, 1e-9),
             WithinRel(std::exp(-3.0) - std::exp(-3.5), 1e-8));
  CHECK(ExpectedImprovementLog(0.0, 1.0, 1e-9) == 0.0);

  // SMAC sets EI = 0 where σ = 0.
  CHECK(ExpectedImprovementLog(0.0, -1.0, 0.0) == 0.0);
  CHECK(ExpectedImprovementLog(0.0, 1.0, 0.0) == 0.0);

  // Far below the incumbent EI is the whole gap; far above it underflows to 0.
  CHECK_THAT(ExpectedImprovementLog(0.0, -40.0, 0.5),
             WithinRel(1.0 - std::exp(-40.0 + 0.125), 1e-14));
  CHECK(ExpectedImprovementLog(0.0, 50.0, 1.0) == 0.0);
}

TEST_CASE("ExpectedImprovementLog decreases in the mean; in the stddev it follows its derivative",
          "[domain][acquisition]") {
  for (double sigma : {0.01, 0.1, 0.5, 1.0, 3.0}) {
    double previous = kInf;
    for (double mu = -3.0; mu <= 3.0; mu += 0.05) {
      const double ei = ExpectedImprovementLog(0.0, mu, sigma);
      INFO("sigma = " << sigma << ", mu = " << mu);
      CHECK(ei >= 0.0);
      if (ei > 0.0) CHECK(ei < previous);
      previous = ei;
    }
  }
  // dEI/dσ = e^(μ + σ²/2) (φ(z) − σ Φ(z)), z = v − σ. For μ ≥ η (v ≤ 0),
  // Mills' inequality Φ(−x) < φ(x)/x makes it positive: EI grows with σ.
  for (double mu : {0.0, 0.5, 2.0}) {
    double previous = -1.0;
    for (double sigma = 0.05; sigma <= 4.0; sigma += 0.05) {
      const double ei = ExpectedImprovementLog(0.0, mu, sigma);
      INFO("mu = " << mu << ", sigma = " << sigma);
      CHECK(ei > previous);
      previous = ei;
    }
  }
  // Below the incumbent the lognormal's mean e^(μ + σ²/2) grows with σ and
  // EI falls once σ Φ(z) > φ(z); the sign of the derivative predicts it.
  int falling = 0;
  for (double mu : {-2.0, -0.5}) {
    for (double sigma = 0.05; sigma <= 4.0; sigma += 0.05) {
      const double h = 1e-6;
      const double slope = (ExpectedImprovementLog(0.0, mu, sigma + h) -
                            ExpectedImprovementLog(0.0, mu, sigma - h)) / (2.0 * h);
      const double z = -mu / sigma - sigma;
      const double pdf = std::exp(-0.5 * z * z) / std::sqrt(2.0 * M_PI);
      const double cdf = 0.5 * std::erfc(-z / std::sqrt(2.0));
      const double expected = std::exp(mu + 0.5 * sigma * sigma) * (pdf - sigma * cdf);
      INFO("mu = " << mu << ", sigma = " << sigma);
      CHECK_THAT(slope, WithinAbs(expected, 1e-6));
      if (expected < 0.0) ++falling;
    }
  }
  CHECK(falling > 50);
}

TEST_CASE("LogExpectedImprovementLog matches high-precision values", "[domain][acquisition]") {
  // {η, μ, σ, ln EI}: ln of e^η Φ(v) − e^(μ + σ²/2) Φ(v − σ) evaluated by
  // mpmath 1.3.0 at 400 decimal digits (mp.ncdf, mp.exp, mp.log) from the
  // exact binary values of these doubles, printed to 20 digits.
  struct Case {
    double eta, mean, stddev, log_ei;
  };
  const Case cases[] = {
      {0.0, 0.0, 1.0, -1.4337142903236975907},
      {-1.0, 2.0, 0.5, -24.346743410949364234},  // v = −6, the tail boundary
      {0.0, 5.0, 0.1, -1261.0487635771675086},   // EI ≈ e^−1261: underflows
      {0.0, 3.0, 0.001, -4500023.8394296139663},
      {-2.0, -2.5, 2.0, -2.8694700291561399034},
      {0.0, -10.0, 3.0, -0.0030105365754936695285},
      {0.0, 1.0, 1e-05, -5000000035.4577141105},
      {0.0, 0.5, 0.1, -19.064824158818708355},
      {0.0, 1e-05, 1e-06, -69.368632691278155097},
      {0.0, 1e-07, 1e-06, -14.862664477673687256},  // tiny σ and |v|
      {0.0, 40.0, 5.0, -35.983887941068846825},
      {1.0, 0.5, 10.0, 0.26662855112278374321},
      {-3.0, -2.9, 0.05, -10.781379343608696145},
      {0.0, 0.0, 1e-05, -12.431870264731889308},
      {0.0, 6e-05, 1e-05, -34.091806406342740378},
      // The worst of 3000 random checks (v = −5.66, σ = 2.1e-4: just above
      // the series, where the Mills-ratio difference cancels most).
      {-2.8630186634858084, -2.861829406478608, 0.00020994526775409668, -31.847943516000603385},
      {0.0, 0.0006, 0.0001, -31.789235256069712537},  // v = −6
      {0.0, -0.5, 0.0001, -0.93275213727465903355},
      {0.0, 30.0, 2.0, -118.27872089924028426},
      {0.0, 0.001, 1e-07, -50000035.457714964732},
      // Just inside the small-σ series (σ (1 + |v|) < 1e-3), where its
      // truncation error is largest.
      {0.0, 0.0, 0.00099, -7.8373644043093848001},
      {0.0, -0.00066, 0.00033, -7.3194445976099415334},  // v = 2
      {0.0, 0.0012, 0.0002, -31.096103567203663446},     // v = −6
      // Large σ: e^(μ + σ²/2) is astronomically large and Φ(v − σ) tiny.
      {0.0, -40.0, 20.0, -0.026077539380975183264},
      {0.0, -2000.0, 1000.0, -0.023068269385561299255},
      {0.0, -1e10, 1e10, -0.17275377905220988662},
      {-1.0, 3.0, 50.0, -1.7761350816761175337},
  };
  for (const Case& c : cases) {
    INFO("eta = " << c.eta << ", mean = " << c.mean << ", stddev = " << c.stddev);
    const double got = LogExpectedImprovementLog(c.eta, c.mean, c.stddev);
    // The documented bound: 1e-11 · max(1, |ln EI|).
    CHECK_THAT(got, WithinAbs(c.log_ei, 1e-11 * std::max(1.0, std::abs(c.log_ei))));
    if (c.log_ei > -700.0) {
      CHECK_THAT(ExpectedImprovementLog(c.eta, c.mean, c.stddev),
                 WithinRel(std::exp(c.log_ei), 1e-6));
    }
  }
}

TEST_CASE("LogExpectedImprovementLog equals ln(EI) where EI is representable",
          "[domain][acquisition]") {
  int compared = 0;
  for (double sigma : {0.003, 0.05, 0.3, 1.0, 2.5, 8.0}) {
    for (double mu = -5.0; mu <= 40.0; mu += 0.1) {
      const double ei = ExpectedImprovementLog(0.0, mu, sigma);
      if (!(ei > 1e-300)) continue;
      ++compared;
      const double log_ei = LogExpectedImprovementLog(0.0, mu, sigma);
      INFO("sigma = " << sigma << ", mu = " << mu << ", EI = " << ei);
      // The plain formula cancels (relative error ~ |v|/σ ulps); log space does not.
      CHECK_THAT(log_ei, WithinAbs(std::log(ei), 1e-8 * std::max(1.0, std::abs(log_ei))));
    }
  }
  CHECK(compared > 500);
  CHECK(AcquisitionScore(AcquisitionKind::kLogExpectedImprovementLog, -1.0, -0.7, 0.4) ==
        LogExpectedImprovementLog(-1.0, -0.7, 0.4));
  CHECK(AcquisitionScore(AcquisitionKind::kExpectedImprovementLog, -1.0, -0.7, 0.4) ==
        ExpectedImprovementLog(-1.0, -0.7, 0.4));
}

TEST_CASE("LogExpectedImprovementLog stays finite and monotone where EI underflows",
          "[domain][acquisition]") {
  // In the mean: from the incumbent out to 10^8 σ, across the v = −6 switch
  // and well past EI = 0.
  for (double sigma : {1e-5, 0.01, 1.0, 30.0}) {
    double previous = kInf;
    int underflowed = 0;
    for (double v = 2.0; v > -1e8; v = v > -10.0 ? v - 0.01 : v * 1.05) {
      const double mu = -v * sigma;
      const double log_ei = LogExpectedImprovementLog(0.0, mu, sigma);
      INFO("sigma = " << sigma << ", v = " << v);
      REQUIRE(std::isfinite(log_ei));
      REQUIRE(log_ei < previous);
      previous = log_ei;
      if (ExpectedImprovementLog(0.0, mu, sigma) == 0.0) ++underflowed;
    }
    CHECK(underflowed > 100);
  }
  // In the stddev, with the mean far above the incumbent.
  for (double mu : {1.0, 50.0, 1e4}) {
    double previous = -kInf;
    for (double sigma = 1e-4; sigma < 200.0; sigma *= 1.02) {
      const double log_ei = LogExpectedImprovementLog(0.0, mu, sigma);
      INFO("mu = " << mu << ", sigma = " << sigma);
      REQUIRE(std::isfinite(log_ei));
      REQUIRE(log_ei > previous);
      previous = log_ei;
    }
  }
  // Continuity across the formula switches (v = −6 and the small-σ series):
  // the two sides agree to well below the grid steps above.
  for (double sigma : {1e-3, 0.2, 2.0}) {
    const double below = LogExpectedImprovementLog(0.0, 6.0 * sigma * (1.0 + 1e-13), sigma);
    const double above = LogExpectedImprovementLog(0.0, 6.0 * sigma * (1.0 - 1e-13), sigma);
    CHECK_THAT(above - below, WithinAbs(0.0, 1e-9 * std::abs(above)));
  }
  for (double v : {0.0, -3.0, 2.0}) {
    // σ (1 + |v|) = 1e-3.
    const double sigma = 1e-3 / (1.0 + std::abs(v));
    const double below = LogExpectedImprovementLog(0.0, -v * sigma, sigma * (1.0 - 1e-12));
    const double above = LogExpectedImprovementLog(0.0, -v * sigma, sigma * (1.0 + 1e-12));
    CHECK_THAT(above - below, WithinAbs(0.0, 1e-10 * std::abs(above)));
  }
}

TEST_CASE("LogExpectedImprovementLog at stddev 0 is the sigma -> 0 limit",
          "[domain][acquisition]") {
  CHECK_THAT(LogExpectedImprovementLog(0.0, -1.0, 0.0),
             WithinAbs(std::log(1.0 - std::exp(-1.0)), 1e-15));
  CHECK_THAT(LogExpectedImprovementLog(0.0, -1.0, 1e-9),
             WithinAbs(LogExpectedImprovementLog(0.0, -1.0, 0.0), 1e-8));
  CHECK(LogExpectedImprovementLog(0.0, 0.0, 0.0) == -kInf);
  CHECK(LogExpectedImprovementLog(0.0, 2.0, 0.0) == -kInf);
}

TEST_CASE("Acquisition functions reject invalid arguments", "[domain][acquisition]") {
  CHECK_THROWS_AS(ExpectedImprovementLog(0.0, 0.0, -1.0), InvalidArgument);
  CHECK_THROWS_AS(ExpectedImprovementLog(kNaN, 0.0, 1.0), InvalidArgument);
  CHECK_THROWS_AS(LogExpectedImprovementLog(0.0, kNaN, 1.0), InvalidArgument);
  CHECK_THROWS_AS(LogExpectedImprovementLog(0.0, 0.0, kInf), InvalidArgument);
  CHECK_THROWS_AS(AcquisitionScore(AcquisitionKind::kExpectedImprovementLog, 0.0, kInf, 1.0),
                  InvalidArgument);
}

}  // namespace
}  // namespace boptgmm
