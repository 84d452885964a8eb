#include <cmath>
#include <limits>

#include <catch2/catch.hpp>

#include "boptgmm/domain/bits.h"
#include "boptgmm/domain/gmm.h"

namespace boptgmm {
namespace {

TEST_CASE("BitEqual tells values apart by their bits, not by ==", "[domain][bits]") {
  CHECK(BitEqual(1.5, 1.5));
  CHECK_FALSE(BitEqual(0.0, -0.0));  // == says equal
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK(BitEqual(nan, nan));  // == says different
  CHECK_FALSE(BitEqual(1.0, std::nextafter(1.0, 2.0)));
}

TEST_CASE("BitEqual on arrays compares shape and every entry", "[domain][bits]") {
  // Empty vectors hold a null pointer; comparing them must touch no memory.
  CHECK(BitEqual(Eigen::VectorXd(), Eigen::VectorXd()));
  CHECK_FALSE(BitEqual(Eigen::VectorXd(), Eigen::VectorXd::Zero(1)));
  CHECK_FALSE(BitEqual(Eigen::MatrixXd::Zero(2, 3), Eigen::MatrixXd::Zero(3, 2)));
  Eigen::MatrixXd a = Eigen::MatrixXd::Random(3, 4);
  Eigen::MatrixXd b = a;
  CHECK(BitEqual(a, b));
  b(2, 3) = -b(2, 3);
  CHECK_FALSE(BitEqual(a, b));
  // Expressions with strides compare without copies.
  CHECK(BitEqual(a.row(1).transpose(), a.transpose().col(1)));
  CHECK_FALSE(BitEqual(a.row(0), a.row(1)));
}

TEST_CASE("BitEqual on mixtures", "[domain][bits]") {
  const Gmm a(Eigen::Vector2d(0.25, 0.75), {Eigen::Vector2d(0, 1), Eigen::Vector2d(2, 3)},
              {Eigen::Matrix2d::Identity(), 2.0 * Eigen::Matrix2d::Identity()}, 1);
  CHECK(BitEqual(a, a));
  const Gmm moved(Eigen::Vector2d(0.25, 0.75), {Eigen::Vector2d(0, 1), Eigen::Vector2d(2, 3.5)},
                  {Eigen::Matrix2d::Identity(), 2.0 * Eigen::Matrix2d::Identity()}, 1);
  CHECK_FALSE(BitEqual(a, moved));
}

TEST_CASE("Fnv1a is the published 64-bit FNV-1a", "[domain][bits]") {
  // Test vectors of the FNV reference (empty input, "a", "foobar").
  CHECK(Fnv1a().value() == 0xcbf29ce484222325ULL);
  CHECK(Fnv1a().Add("a", 1).value() == 0xaf63dc4c8601ec8cULL);
  CHECK(Fnv1a().Add("foobar", 6).value() == 0x85944171f73967e8ULL);
  CHECK(Fnv1a().Add("a", 1).Hex() == "af63dc4c8601ec8c");
  // Arrays hash their entries' bytes in column order, so a matrix and the
  // same doubles fed one by one agree.
  const Eigen::Matrix2d m = (Eigen::Matrix2d() << 1, 2, 3, 4).finished();
  Fnv1a by_hand;
  for (const double v : {1.0, 3.0, 2.0, 4.0}) by_hand.Add(&v, sizeof v);
  CHECK(Fnv1a().Add(m).value() == by_hand.value());
  CHECK(Fnv1a().Add(m).value() != Fnv1a().Add(m.transpose()).value());
}

}  // namespace
}  // namespace boptgmm
