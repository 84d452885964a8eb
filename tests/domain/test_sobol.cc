#include <algorithm>
#include <cmath>
#include <cstdint>
#include <set>
#include <vector>

#include <catch2/catch.hpp>
#include <Eigen/Core>

#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/optimizer/sobol.h"
#include "boptgmm/domain/random.h"

namespace boptgmm {
namespace {

// Hickernell's centred L2 discrepancy (squared) of the rows of `points`.
double CentredL2DiscrepancySquared(const Eigen::MatrixXd& points) {
  const Eigen::Index n = points.rows();
  const Eigen::Index d = points.cols();
  double single = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    double product = 1.0;
    for (Eigen::Index k = 0; k < d; ++k) {
      const double c = std::abs(points(i, k) - 0.5);
      product *= 1.0 + 0.5 * c - 0.5 * c * c;
    }
    single += product;
  }
  double pairs = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) {
      double product = 1.0;
      for (Eigen::Index k = 0; k < d; ++k) {
        const double ci = std::abs(points(i, k) - 0.5);
        const double cj = std::abs(points(j, k) - 0.5);
        product *= 1.0 + 0.5 * ci + 0.5 * cj - 0.5 * std::abs(points(i, k) - points(j, k));
      }
      pairs += product;
    }
  }
  return std::pow(13.0 / 12.0, static_cast<double>(d)) - 2.0 / n * single + pairs / (n * n);
}

// Index of the dyadic interval of width 2^-bits holding u ∈ [0, 1).
int Bin(double u, int bits) { return static_cast<int>(std::floor(std::ldexp(u, bits))); }

TEST_CASE("ScrambledSobol points lie in the unit cube and are distinct", "[domain][sobol]") {
  RandomEngine rng(11);
  const Eigen::MatrixXd points = ScrambledSobol(5, 1024, rng);
  REQUIRE(points.rows() == 1024);
  REQUIRE(points.cols() == 5);
  CHECK(points.minCoeff() >= 0.0);
  CHECK(points.maxCoeff() < 1.0);

  std::set<std::vector<double>> rows;
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    std::vector<double> row(5);
    for (int k = 0; k < 5; ++k) row[k] = points(i, k);
    rows.insert(row);
  }
  CHECK(rows.size() == 1024);
}

TEST_CASE("ScrambledSobol stratifies every coordinate in blocks of 2^m points",
          "[domain][sobol]") {
  RandomEngine rng(5);
  const int dims = 12;
  const int m = 7;
  const int block = 1 << m;
  const Eigen::MatrixXd points = ScrambledSobol(dims, 2 * block, rng);
  // Both the first block [0, 2^m) and the second [2^m, 2^(m+1)) put exactly
  // one point in each interval [j/2^m, (j+1)/2^m) of every coordinate.
  for (int first : {0, block}) {
    for (int k = 0; k < dims; ++k) {
      std::vector<int> hits(block, 0);
      for (int i = first; i < first + block; ++i) ++hits[Bin(points(i, k), m)];
      INFO("block starting at " << first << ", coordinate " << k);
      CHECK(*std::min_element(hits.begin(), hits.end()) == 1);
      CHECK(*std::max_element(hits.begin(), hits.end()) == 1);
    }
  }
}

TEST_CASE("ScrambledSobol's first two coordinates form a (0, m, 2)-net", "[domain][sobol]") {
  // Sobol's first two dimensions are a (0, 2)-sequence; a linear matrix
  // scramble with digital shift keeps that, so every elementary box of area
  // 2^-m holds exactly one of the first 2^m points.
  RandomEngine rng(21);
  const int m = 8;
  const Eigen::MatrixXd points = ScrambledSobol(2, 1 << m, rng);
  for (int a = 0; a <= m; ++a) {
    const int b = m - a;
    std::vector<int> hits(1 << m, 0);
    for (int i = 0; i < points.rows(); ++i) {
      ++hits[(Bin(points(i, 0), a) << b) + Bin(points(i, 1), b)];
    }
    INFO("boxes 2^-" << a << " x 2^-" << b);
    CHECK(*std::min_element(hits.begin(), hits.end()) == 1);
    CHECK(*std::max_element(hits.begin(), hits.end()) == 1);
  }
}

TEST_CASE("ScrambledSobol has lower discrepancy than uniform random points",
          "[domain][sobol]") {
  const int n = 256;
  RandomEngine rng(3);
  const double sobol = CentredL2DiscrepancySquared(ScrambledSobol(2, n, rng));
  std::vector<double> random;
  for (int set = 0; set < 9; ++set) {
    Eigen::MatrixXd points(n, 2);
    for (int i = 0; i < n; ++i) {
      points(i, 0) = UniformUnit(rng);
      points(i, 1) = UniformUnit(rng);
    }
    random.push_back(CentredL2DiscrepancySquared(points));
  }
  std::sort(random.begin(), random.end());
  INFO("Sobol CD^2 = " << sobol << ", random min " << random.front() << ", median "
                       << random[4]);
  CHECK(sobol < random[4]);
  // Not just better than the median: a net is better than every random set,
  // by a wide margin (the expected random CD^2 is O(1/n), a net's O(log n / n)^2).
  CHECK(sobol < 0.2 * random.front());
}

TEST_CASE("ScrambledSobol is a function of the engine state", "[domain][sobol]") {
  RandomEngine a(42);
  RandomEngine b(42);
  RandomEngine c(43);
  const Eigen::MatrixXd pa = ScrambledSobol(4, 64, a);
  const Eigen::MatrixXd pb = ScrambledSobol(4, 64, b);
  const Eigen::MatrixXd pc = ScrambledSobol(4, 64, c);
  CHECK(pa == pb);
  CHECK((pa - pc).cwiseAbs().maxCoeff() > 0.01);
  // Both engines advanced identically.
  CHECK(a() == b());

  // The scramble is drawn before any point, so a shorter design is a prefix.
  RandomEngine d(42);
  const Eigen::MatrixXd prefix = ScrambledSobol(4, 10, d);
  CHECK(prefix == pa.topRows(10));
}

TEST_CASE("ScrambledSobol applies a matrix scramble, not only a digital shift",
          "[domain][sobol]") {
  // Under a digital shift alone, point i XOR point 0 would be the unscrambled
  // point i for every seed; the random matrix makes it depend on the seed.
  const auto digits = [](double u) { return static_cast<std::uint64_t>(std::ldexp(u, 53)); };
  RandomEngine a(1);
  RandomEngine b(2);
  const Eigen::MatrixXd pa = ScrambledSobol(3, 64, a);
  const Eigen::MatrixXd pb = ScrambledSobol(3, 64, b);
  int differing = 0;
  for (int i = 1; i < 64; ++i) {
    for (int k = 0; k < 3; ++k) {
      const std::uint64_t da = digits(pa(i, k)) ^ digits(pa(0, k));
      const std::uint64_t db = digits(pb(i, k)) ^ digits(pb(0, k));
      differing += da != db ? 1 : 0;
    }
  }
  CHECK(differing > 150);  // of 189
}

TEST_CASE("ScrambledSobol's first point is scrambled away from the origin", "[domain][sobol]") {
  RandomEngine rng(8);
  const Eigen::MatrixXd points = ScrambledSobol(6, 1, rng);
  REQUIRE(points.rows() == 1);
  CHECK(points.row(0).minCoeff() > 0.0);
}

TEST_CASE("ScrambledSobol rejects bad arguments and allows an empty design",
          "[domain][sobol]") {
  RandomEngine rng(1);
  CHECK_THROWS_AS(ScrambledSobol(0, 4, rng), InvalidArgument);
  CHECK_THROWS_AS(ScrambledSobol(3668, 4, rng), InvalidArgument);
  CHECK_THROWS_AS(ScrambledSobol(2, -1, rng), InvalidArgument);
  const Eigen::MatrixXd empty = ScrambledSobol(3, 0, rng);
  CHECK(empty.rows() == 0);
  CHECK(empty.cols() == 3);
  const Eigen::MatrixXd widest = ScrambledSobol(3667, 2, rng);
  CHECK(widest.cols() == 3667);
  CHECK(widest.maxCoeff() < 1.0);
}

}  // namespace
}  // namespace boptgmm
