#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/gmm.h"
#include "boptgmm/domain/optimizer/search_space.h"
#include "boptgmm/domain/update_space.h"

namespace boptgmm {
namespace {

std::string ThrownMessage(const std::function<void()>& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "(nothing thrown)";
}

Eigen::VectorXd Vec(std::initializer_list<double> values) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (const double x : values) v[i++] = x;
  return v;
}

TEST_CASE("A box from plain bounds maps to and from the unit cube", "[domain][optimizer]") {
  const SearchSpace space = SearchSpace::FromBounds(Vec({-5.0, 0.0}), Vec({10.0, 15.0}));
  REQUIRE(space.dimension() == 2);
  CHECK(space.names() == std::vector<std::string>{"x0", "x1"});
  CHECK(space.default_point()[0] == 2.5);
  CHECK(space.default_point()[1] == 7.5);
  CHECK(space.default_unit()[0] == 0.5);
  CHECK(space.default_unit()[1] == 0.5);

  const Eigen::VectorXd x = space.FromUnit(Vec({0.2, 1.0}));
  CHECK(x[0] == Approx(-2.0).margin(1e-12));
  CHECK(x[1] == 15.0);  // the upper face exactly, never beyond
  const Eigen::VectorXd u = space.ToUnit(Vec({-2.0, 3.0}));
  CHECK(u[0] == Approx(0.2).margin(1e-15));
  CHECK(u[1] == Approx(0.2).margin(1e-15));
  CHECK(space.Contains(Vec({10.0, 0.0})));
  CHECK_FALSE(space.Contains(Vec({10.0 + 1e-9, 0.0})));
  CHECK_FALSE(space.Contains(Vec({1.0})));
  CHECK_FALSE(space.Contains(Vec({std::nan(""), 1.0})));
}

TEST_CASE("Bad bounds, names and default points are rejected by name", "[domain][optimizer]") {
  CHECK_THAT(ThrownMessage([] { SearchSpace::FromBounds(Eigen::VectorXd(), Eigen::VectorXd()); }),
             Catch::Contains("empty"));
  CHECK_THAT(ThrownMessage([] { SearchSpace::FromBounds(Vec({0.0, 1.0}), Vec({1.0, 0.5})); }),
             Catch::Contains("parameter 1") && Catch::Contains("inverted"));
  CHECK_THAT(ThrownMessage([] { SearchSpace::FromBounds(Vec({2.0}), Vec({2.0})); }),
             Catch::Contains("lower 2 >= upper 2"));
  CHECK_THAT(ThrownMessage([] { SearchSpace::FromBounds(Vec({0.0}), Vec({1.0, 2.0})); }),
             Catch::Contains("lower has 1 entries but upper has 2"));
  CHECK_THAT(ThrownMessage([] {
               SearchSpace::FromBounds(Vec({0.0}), Vec({std::numeric_limits<double>::infinity()}));
             }),
             Catch::Contains("upper[0]") && Catch::Contains("not finite"));
  CHECK_THAT(ThrownMessage([] { SearchSpace::FromBounds(Vec({0.0}), Vec({1.0}), {"a", "b"}); }),
             Catch::Contains("2 names for 1 parameters"));

  const SearchSpace space = SearchSpace::FromBounds(Vec({0.0, 0.0}), Vec({1.0, 4.0}), {"a", "b"});
  CHECK_THAT(ThrownMessage([&] { space.WithDefaultPoint(Vec({0.5, 5.0})); }),
             Catch::Contains("parameter 1 = 5 not in [0, 4]"));
  CHECK_THAT(ThrownMessage([&] { space.FromUnit(Vec({0.5})); }),
             Catch::Contains("has 1 entries, the space has 2"));
  const SearchSpace moved = space.WithDefaultPoint(Vec({0.25, 1.0}));
  CHECK(moved.default_unit()[0] == 0.25);
  CHECK(moved.default_unit()[1] == 0.25);
  CHECK(space.default_point()[1] == 2.0);  // the original is untouched
}

TEST_CASE("A search space built from an update space keeps its box and identity",
          "[domain][optimizer]") {
  const int state_dim = 3;
  std::vector<Eigen::VectorXd> means{Eigen::VectorXd::Zero(6), Eigen::VectorXd::Ones(6)};
  std::vector<Eigen::MatrixXd> covariances{Eigen::MatrixXd::Identity(6, 6),
                                           Eigen::MatrixXd::Identity(6, 6)};
  const Gmm gmm(Vec({0.4, 0.6}), means, covariances, state_dim);
  UpdateSpaceOptions options;
  options.operators = UpdateOperators::Parse("weights+means");
  const UpdateSpace update_space(gmm, options);
  const SearchSpace space = SearchSpace::FromUpdateSpace(update_space);

  REQUIRE(space.dimension() == update_space.dimension());
  CHECK(space.dimension() == 8);  // 2 weights + 2·3 mean coordinates
  CHECK(space.lower() == update_space.lower());
  CHECK(space.upper() == update_space.upper());
  CHECK(space.names() == update_space.names());
  CHECK(space.default_point() == update_space.Identity());
  for (int i = 0; i < space.dimension(); ++i) {
    CHECK(space.default_unit()[i] == Approx(0.5).margin(1e-12));
  }
}

}  // namespace
}  // namespace boptgmm
