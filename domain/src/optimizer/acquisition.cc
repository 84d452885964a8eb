#include "boptgmm/domain/optimizer/acquisition.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <boost/math/special_functions/erf.hpp>

#include "boptgmm/domain/errors.h"

namespace boptgmm {
namespace {

constexpr double kHalfLog2Pi = 0.918938533204672741780329736406;  // ln(2π)/2
constexpr double kSqrtHalfPi = 1.253314137315500251207882642406;  // √(π/2)
constexpr double kInvSqrt2 = 0.707106781186547524400844362105;
constexpr double kLn2 = 0.693147180559945309417232121458;

// Boost.Math's default policy evaluates double functions in long double
// (x87), several times slower; double precision is all the formulas need.
using DoublePolicy = boost::math::policies::policy<boost::math::policies::promote_double<false>>;

double Erfc(double x) { return boost::math::erfc(x, DoublePolicy()); }

// From this many standard deviations below the mean on, lower-tail Mills
// ratios come from Laplace's continued fraction, which converges quickly
// there and never underflows (erfc does, near 38 σ).
constexpr double kTailStart = 6.0;

// Terms that bring the continued fraction within ~1e-17 (relative) of the
// Mills ratio at u, one or two more than mpmath showed were needed at each
// bracket's lower end.
int ContinuedFractionTerms(double u) {
  struct Bracket {
    double from;
    int terms;
  };
  static constexpr Bracket kBrackets[] = {
      {1000.0, 3}, {200.0, 4}, {100.0, 5}, {50.0, 6}, {30.0, 7}, {24.0, 8},
      {20.0, 9},   {16.0, 10}, {12.0, 12}, {10.0, 14}, {8.0, 16},
  };
  for (const Bracket& b : kBrackets) {
    if (u >= b.from) return b.terms;
  }
  return 22;  // kTailStart = 6 needs 21
}

// Φ(−u) / φ(u) for u ≥ kTailStart: 1 / (u + 1 / (u + 2 / (u + 3 / ...))).
double TailMillsRatio(double u) {
  double t = 0.0;
  for (int k = ContinuedFractionTerms(u); k >= 1; --k) t = k / (u + t);
  return 1.0 / (u + t);
}

// Φ(z) / φ(z) for z ≤ 0.
double LowerMillsRatio(double z) {
  const double u = -z;
  if (u >= kTailStart) return TailMillsRatio(u);
  return kSqrtHalfPi * Erfc(u * kInvSqrt2) * std::exp(0.5 * u * u);
}

double NormalCdf(double z) { return 0.5 * Erfc(-z * kInvSqrt2); }

// ln Φ(z), accurate in both tails.
double LogNormalCdf(double z) {
  if (z >= 0.0) return std::log1p(-0.5 * Erfc(z * kInvSqrt2));
  if (z > -kTailStart) return std::log(0.5 * Erfc(-z * kInvSqrt2));
  return -0.5 * z * z - kHalfLog2Pi + std::log(TailMillsRatio(-z));
}

// ln(1 − e^(−x)) for x > 0 (Mächler's split between the two stable forms).
double Log1mExp(double x) {
  return x < kLn2 ? std::log(-std::expm1(-x)) : std::log1p(-std::exp(-x));
}

// Where σ (1 + |v|) is below this, ln(EI / e^η) comes from its series in σ:
// the closed forms would subtract nearly equal numbers (losing ~1/(σ(1 + |v|))
// ulps), while the series' first omitted term is ~(σ (1 + |v|))⁵ / 120.
constexpr double kSeriesBelow = 1e-3;

// ln(EI / e^η) for −6 ≤ v and small σ: E[(1 − e^(−σT))⁺] with T = v − Z,
// Z ~ N(0, 1), is Σ_k (−1)^(k+1) σ^k m_k / k!, m_k = E[(T⁺)^k], and
// m_k = v m_(k−1) + (k − 1) m_(k−2) from m_0 = Φ(v), m_1 = v Φ(v) + φ(v).
double LogImprovementSmallSigma(double v, double sigma) {
  const double m0 = NormalCdf(v);
  const double m1 = v * m0 + std::exp(-0.5 * v * v - kHalfLog2Pi);
  const double m2 = v * m1 + m0;
  const double m3 = v * m2 + 2.0 * m1;
  const double m4 = v * m3 + 3.0 * m2;
  const double series = m1 - sigma * (m2 / 2.0 - sigma * (m3 / 6.0 - sigma * m4 / 24.0));
  return std::log(sigma) + std::log(series);
}

// b = ln(e^(σ²/2 − σv) Φ(v − σ)): the subtracted term of EI / e^η, in logs.
// Deep in Φ's tail ln Φ(v − σ) = −(v − σ)²/2 − ln √(2π) + ln g(σ − v), and
// the σ²/2 − σv cancels against it exactly, leaving −v²/2 − ln √(2π) + ln g;
// evaluating the parts separately would lose everything at large σ.
double LogSubtractedTerm(double v, double sigma) {
  if (v - sigma < -kTailStart) {
    return -0.5 * v * v - kHalfLog2Pi + std::log(TailMillsRatio(sigma - v));
  }
  return 0.5 * sigma * sigma - sigma * v + LogNormalCdf(v - sigma);
}

// ln(Φ(v) − e^(σ²/2 − σv) Φ(v − σ)) = ln(EI / e^η) for σ > 0.
double LogScaledImprovement(double v, double sigma) {
  if (v < -kTailStart) {
    // = ln φ(v) + ln(g(u1) − g(u2)), g the tail Mills ratio, u1 = −v,
    // u2 = u1 + σ. The difference is carried through the continued fraction
    // level by level, δ_k = T_k(u2) − T_k(u1), so it never cancels.
    const double u1 = -v;
    const double u2 = u1 + sigma;
    double t1 = 0.0;
    double t2 = 0.0;
    double delta = 0.0;
    for (int k = ContinuedFractionTerms(u1); k >= 1; --k) {
      const double a1 = u1 + t1;
      const double a2 = u2 + t2;
      // δ's own chain is one add and one multiply per level; the divisions
      // only feed it (an overflowing a1·a2, at |v| > 1e154, gives δ = 0, the limit).
      delta = -(sigma + delta) * (k / (a1 * a2));
      t1 = k / a1;
      t2 = k / a2;
    }
    return -0.5 * v * v - kHalfLog2Pi + std::log(sigma + delta) - std::log(u1 + t1) -
           std::log(u2 + t2);
  }
  if (sigma * (1.0 + std::abs(v)) < kSeriesBelow) return LogImprovementSmallSigma(v, sigma);
  if (v < 0.0) {
    // ln φ(v) + ln(R(v) − R(v − σ)), R(z) = Φ(z)/φ(z) increasing, so the
    // difference is positive; it loses up to ~(1 + |v|)/σ ulps, ≤ ~5e4 (1e-11)
    // as the series takes the smaller σ.
    const double difference = LowerMillsRatio(v) - LowerMillsRatio(v - sigma);
    return -0.5 * v * v - kHalfLog2Pi + std::log(difference);
  }
  // ln Φ(v) + ln(1 − e^(b − a)).
  const double a = LogNormalCdf(v);
  return a + Log1mExp(a - LogSubtractedTerm(v, sigma));
}

void CheckAcquisitionArguments(const char* function, double eta, double mean, double stddev) {
  if (std::isfinite(eta) && std::isfinite(mean) && std::isfinite(stddev) && stddev >= 0.0) {
    return;
  }
  std::ostringstream message;
  message.precision(17);
  message << function << ": need finite eta and mean and a finite stddev >= 0; got eta = "
          << eta << ", mean = " << mean << ", stddev = " << stddev;
  throw InvalidArgument(message.str());
}

}  // namespace

Eigen::VectorXd EncodeCostsLogScaled(const Eigen::VectorXd& costs) {
  if (costs.size() == 0) throw InvalidArgument("EncodeCostsLogScaled: costs is empty");
  if (!costs.allFinite()) {
    throw InvalidArgument("EncodeCostsLogScaled: costs contains a NaN or infinite value");
  }
  std::vector<double> sorted(costs.data(), costs.data() + costs.size());
  std::sort(sorted.begin(), sorted.end());
  const double lowest = sorted.front();
  const double highest = sorted.back();

  // numpy.percentile(costs, 5), method "linear", including numpy's lerp.
  const double position = 0.05 * static_cast<double>(sorted.size() - 1);
  const auto below = static_cast<std::size_t>(std::floor(position));
  const std::size_t above = std::min(below + 1, sorted.size() - 1);
  const double t = position - static_cast<double>(below);
  const double lo = sorted[below];
  const double hi = sorted[above];
  const double p5 = t >= 0.5 ? hi - (hi - lo) * (1.0 - t) : lo + (hi - lo) * t;

  // y − m0 with m0 = 2·y_min − p5 − 1e-10, regrouped so the 1e-10 is not
  // absorbed by large costs (which would give ln 0): every part is ≥ 0.
  // All-equal costs give (1e-10 / 1e-10) = 1, so they all encode to 0.
  const double offset = (p5 - lowest) + 1e-10;
  const double scale = (highest - lowest) + offset;
  Eigen::VectorXd encoded(costs.size());
  for (Eigen::Index i = 0; i < costs.size(); ++i) {
    encoded[i] = std::log(((costs[i] - lowest) + offset) / scale);
  }
  return encoded;
}

double ExpectedImprovementLog(double eta, double mean, double stddev) {
  CheckAcquisitionArguments("ExpectedImprovementLog", eta, mean, stddev);
  if (stddev == 0.0) return 0.0;
  const double v = (eta - mean) / stddev;
  // SMAC's formula, with e^(μ + σ²/2) Φ(v − σ) = e^(η + b) taken in logs so
  // that a huge e^(μ + σ²/2) meeting a vanishing Φ(v − σ) cannot give ∞ · 0.
  const double ei = std::exp(eta) * NormalCdf(v) - std::exp(eta + LogSubtractedTerm(v, stddev));
  return std::max(ei, 0.0);
}

double LogExpectedImprovementLog(double eta, double mean, double stddev) {
  CheckAcquisitionArguments("LogExpectedImprovementLog", eta, mean, stddev);
  if (stddev == 0.0) {
    // The σ → 0 limit, ln(e^η − e^μ)⁺, rather than SMAC's EI = 0 at σ = 0.
    if (mean >= eta) return -std::numeric_limits<double>::infinity();
    return eta + Log1mExp(eta - mean);
  }
  return eta + LogScaledImprovement((eta - mean) / stddev, stddev);
}

double AcquisitionScore(AcquisitionKind kind, double eta, double mean, double stddev) {
  switch (kind) {
    case AcquisitionKind::kExpectedImprovementLog:
      return ExpectedImprovementLog(eta, mean, stddev);
    case AcquisitionKind::kLogExpectedImprovementLog:
      return LogExpectedImprovementLog(eta, mean, stddev);
  }
  throw InvalidArgument("AcquisitionScore: unknown AcquisitionKind " +
                        std::to_string(static_cast<int>(kind)));
}

}  // namespace boptgmm
