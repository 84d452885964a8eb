#include <cmath>
#include <functional>
#include <vector>

#include <catch2/catch.hpp>

#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/optimizer/acquisition_maximizer.h"
#include "boptgmm/domain/random.h"

namespace boptgmm {
namespace {

// A score given by a function of one point, counting its evaluations.
class FunctionSurface final : public AcquisitionSurface {
 public:
  explicit FunctionSurface(std::function<double(const Eigen::VectorXd&)> f) : f_(std::move(f)) {}
  void Score(const Eigen::MatrixXd& points, Eigen::VectorXd* scores) const override {
    scores->resize(points.rows());
    for (Eigen::Index r = 0; r < points.rows(); ++r) (*scores)[r] = f_(points.row(r).transpose());
    evaluations_ += static_cast<int>(points.rows());
  }
  int evaluations() const { return evaluations_; }

 private:
  std::function<double(const Eigen::VectorXd&)> f_;
  mutable int evaluations_ = 0;
};

Eigen::VectorXd Vec(std::initializer_list<double> values) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (const double x : values) v[i++] = x;
  return v;
}

TEST_CASE("The maximiser finds the maximum of a smooth surface", "[domain][optimizer]") {
  const Eigen::VectorXd peak = Vec({0.3, 0.7, 0.55, 0.2, 0.9});
  const FunctionSurface surface([&](const Eigen::VectorXd& u) { return -(u - peak).squaredNorm(); });
  const AcquisitionMaximizer maximizer(AcquisitionMaximizerOptions{});
  RandomEngine rng(7);
  MaximizerSummary summary;
  const std::vector<ScoredCandidate> result =
      maximizer.Maximize(surface, {Vec({0.9, 0.1, 0.1, 0.9, 0.1})}, UnitRegion::Cube(5), 5, rng,
                         &summary);
  REQUIRE(result.size() == 5);
  CHECK(result[0].source == CandidateSource::kLocalSearch);
  // 10 000 random points in 5-D land ~0.1 from the peak; local search gets
  // far closer.
  CHECK((result[0].unit - peak).lpNorm<Eigen::Infinity>() < 0.02);
  CHECK(result[0].score > -1e-3);
  for (std::size_t i = 1; i < result.size(); ++i) CHECK(result[i - 1].score >= result[i].score);
  CHECK(summary.local_searches == 11);  // the given start + 10 best random candidates
  CHECK(summary.improving_moves > 20);
  CHECK(summary.score_evaluations == surface.evaluations());
}

TEST_CASE("The maximiser stays inside its region and finds the constrained maximum",
          "[domain][optimizer]") {
  const Eigen::VectorXd peak = Vec({0.8, 0.8, 0.1});
  const FunctionSurface surface([&](const Eigen::VectorXd& u) { return -(u - peak).squaredNorm(); });
  AcquisitionMaximizerOptions options;
  options.num_random_candidates = 500;
  const AcquisitionMaximizer maximizer(options);
  const UnitRegion region{Vec({0.2, 0.3, 0.3}), Vec({0.6, 0.5, 0.7})};
  RandomEngine rng(11);
  const std::vector<ScoredCandidate> result =
      maximizer.Maximize(surface, {Vec({0.4, 0.4, 0.5})}, region, 20, rng);
  REQUIRE_FALSE(result.empty());
  for (const ScoredCandidate& c : result) {
    for (int i = 0; i < 3; ++i) {
      CHECK(c.unit[i] >= region.lower[i]);
      CHECK(c.unit[i] <= region.upper[i]);
    }
  }
  // The constrained optimum is the corner (0.6, 0.5, 0.3).
  CHECK(result[0].unit[0] == Approx(0.6).margin(0.01));
  CHECK(result[0].unit[1] == Approx(0.5).margin(0.01));
  CHECK(result[0].unit[2] == Approx(0.3).margin(0.01));
}

TEST_CASE("On a flat surface the maximiser returns random candidates first",
          "[domain][optimizer]") {
  const FunctionSurface surface([](const Eigen::VectorXd&) { return 1.0; });
  AcquisitionMaximizerOptions options;
  options.num_random_candidates = 100;
  options.num_random_starts = 3;
  const AcquisitionMaximizer maximizer(options);
  RandomEngine rng(3);
  const Eigen::VectorXd start = Vec({0.5, 0.5});
  const std::vector<ScoredCandidate> result =
      maximizer.Maximize(surface, {start}, UnitRegion::Cube(2), 10, rng);
  REQUIRE(result.size() == 10);
  for (const ScoredCandidate& c : result) {
    CHECK(c.source == CandidateSource::kRandom);
    CHECK(c.score == 1.0);
  }
  // Random candidates keep their draw order on ties: the first is the first
  // drawn (coordinates take 32 bits each of the engine's 64-bit draws).
  RandomEngine replay(3);
  const std::uint64_t bits = replay();
  CHECK(result[0].unit[0] == (static_cast<double>(bits >> 32) + 0.5) * 0x1.0p-32);
  CHECK(result[0].unit[1] == (static_cast<double>(bits & 0xffffffffu) + 0.5) * 0x1.0p-32);
}

TEST_CASE("Local search steps on a plateau only after exhausting a neighbourhood",
          "[domain][optimizer]") {
  // A staircase with a single better cell: strict improvement is needed to
  // move, plateau walks let the search drift; the step count is bounded by
  // plateau_steps neighbourhoods of 4·D neighbours.
  const FunctionSurface surface([](const Eigen::VectorXd& u) {
    return (u[0] > 0.9 && u[1] > 0.9) ? 2.0 : (u[0] > 0.5 ? 1.0 : 0.0);
  });
  AcquisitionMaximizerOptions options;
  options.num_random_candidates = 0;
  options.num_random_starts = 0;
  const AcquisitionMaximizer maximizer(options);
  RandomEngine rng(5);
  MaximizerSummary summary;
  const std::vector<ScoredCandidate> result =
      maximizer.Maximize(surface, {Vec({0.1, 0.1})}, UnitRegion::Cube(2), 1, rng, &summary);
  REQUIRE(result.size() == 1);
  CHECK(result[0].score >= 1.0);
  // 1 start evaluation, 10 exhausted neighbourhoods of 4·2 neighbours, and at
  // most one more (partial) neighbourhood per improving move.
  CHECK(summary.score_evaluations >= 1 + 10 * 8);
  CHECK(summary.score_evaluations <= 1 + (10 + summary.improving_moves) * 8);
}

TEST_CASE("Neighbour caps bound the work of a local search", "[domain][optimizer]") {
  const Eigen::VectorXd peak = Eigen::VectorXd::Constant(50, 0.37);
  const FunctionSurface surface([&](const Eigen::VectorXd& u) { return -(u - peak).squaredNorm(); });
  AcquisitionMaximizerOptions options;
  options.num_random_candidates = 100;
  options.num_random_starts = 4;
  options.max_neighbour_evaluations = 300;
  const AcquisitionMaximizer maximizer(options);
  RandomEngine rng(9);
  MaximizerSummary summary;
  maximizer.Maximize(surface, {Eigen::VectorXd::Constant(50, 0.9)}, UnitRegion::Cube(50), 3, rng,
                     &summary);
  CHECK(summary.local_searches == 5);
  CHECK(summary.score_evaluations <= 100 + 5 + 5 * 300);
  CHECK(summary.score_evaluations >= 100 + 5 + 5 * 300 - 5 * 64);
}

TEST_CASE("The maximiser is deterministic for a given engine state", "[domain][optimizer]") {
  const FunctionSurface surface([](const Eigen::VectorXd& u) {
    return std::sin(7.0 * u[0]) * std::cos(5.0 * u[1]) + u[2];
  });
  AcquisitionMaximizerOptions options;
  options.num_random_candidates = 2000;
  const AcquisitionMaximizer maximizer(options);
  RandomEngine a(42);
  RandomEngine b(42);
  const auto ra = maximizer.Maximize(surface, {Vec({0.5, 0.5, 0.5})}, UnitRegion::Cube(3), 8, a);
  const auto rb = maximizer.Maximize(surface, {Vec({0.5, 0.5, 0.5})}, UnitRegion::Cube(3), 8, b);
  REQUIRE(ra.size() == rb.size());
  for (std::size_t i = 0; i < ra.size(); ++i) {
    CHECK(ra[i].unit == rb[i].unit);
    CHECK(ra[i].score == rb[i].score);
  }
}

TEST_CASE("The maximiser rejects invalid options and inputs", "[domain][optimizer]") {
  AcquisitionMaximizerOptions bad;
  bad.neighbour_stddev = 0.0;
  bad.plateau_steps = 0;
  std::string error;
  CHECK_FALSE(bad.IsValid(&error));
  CHECK_THAT(error, Catch::Contains("neighbour_stddev 0") && Catch::Contains("plateau_steps 0"));
  CHECK_THROWS_AS(AcquisitionMaximizer(bad), InvalidArgument);

  const AcquisitionMaximizer maximizer(AcquisitionMaximizerOptions{});
  const FunctionSurface surface([](const Eigen::VectorXd&) { return 0.0; });
  RandomEngine rng(1);
  CHECK_THROWS_AS(maximizer.Maximize(surface, {Vec({0.5})}, UnitRegion::Cube(2), 1, rng),
                  InvalidArgument);
  CHECK_THROWS_AS(maximizer.Maximize(surface, {Vec({0.5, 1.5})}, UnitRegion::Cube(2), 1, rng),
                  InvalidArgument);
  CHECK_THROWS_AS(
      maximizer.Maximize(surface, {}, UnitRegion{Vec({0.6, 0.0}), Vec({0.5, 1.0})}, 1, rng),
      InvalidArgument);
}

}  // namespace
}  // namespace boptgmm
