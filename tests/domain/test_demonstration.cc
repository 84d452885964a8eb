#include <cmath>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>

#include "boptgmm/domain/demonstration.h"
#include "boptgmm/domain/errors.h"

namespace boptgmm {
namespace {

using Catch::Matchers::Contains;

// Four samples of a 2-D state with uneven time steps (0.5 s, 1 s, 0.5 s).
Demonstration HandMadeDemo() {
  Demonstration demo;
  demo.times = (Eigen::VectorXd(4) << 0.0, 0.5, 1.5, 2.0).finished();
  demo.positions = (Eigen::MatrixXd(4, 2) << 0, 0,  //
                    1, 2,                           //
                    3, 2,                           //
                    4, 0)
                       .finished();
  return demo;
}

TEST_CASE("backward differences drop the first sample", "[domain][demonstration]") {
  const Eigen::MatrixXd rows = BuildTrainingRows({HandMadeDemo()});
  const Eigen::MatrixXd expected = (Eigen::MatrixXd(3, 4) << 1, 2, 2, 4,  //
                                    3, 2, 2, 0,                           //
                                    4, 0, 2, -4)
                                       .finished();
  REQUIRE(rows.rows() == 3);
  REQUIRE(rows.cols() == 4);
  CHECK(rows.isApprox(expected, 1e-15));
}

TEST_CASE("central differences keep every sample, one-sided at the ends",
          "[domain][demonstration]") {
  const Eigen::MatrixXd rows = BuildTrainingRows(
      {HandMadeDemo()}, {.velocity_estimate = VelocityEstimate::kCentralDifference});
  const Eigen::MatrixXd expected = (Eigen::MatrixXd(4, 4) << 0, 0, 2, 4,  //
                                    1, 2, 2, 4.0 / 3.0,                   //
                                    3, 2, 2, -4.0 / 3.0,                  //
                                    4, 0, 2, -4)
                                       .finished();
  REQUIRE(rows.rows() == 4);
  CHECK(rows.isApprox(expected, 1e-15));
}

TEST_CASE("demonstrations are stacked in order", "[domain][demonstration]") {
  Demonstration second = HandMadeDemo();
  second.positions.array() += 10.0;
  const Eigen::MatrixXd rows = BuildTrainingRows({HandMadeDemo(), second});
  REQUIRE(rows.rows() == 6);
  CHECK(rows(0, 0) == 1.0);
  CHECK(rows(3, 0) == 11.0);
  CHECK(rows(3, 1) == 12.0);
  // Differences are shift invariant.
  CHECK(rows.bottomRightCorner(3, 2).isApprox(rows.topRightCorner(3, 2), 1e-15));
}

TEST_CASE("recorded velocities pass through unchanged", "[domain][demonstration]") {
  Demonstration demo = HandMadeDemo();
  demo.velocities = (Eigen::MatrixXd(4, 2) << 0.1, 0.2,  //
                     0.3, 0.4,                           //
                     0.5, 0.6,                           //
                     0.7, 0.8)
                        .finished();
  for (const VelocityEstimate estimate :
       {VelocityEstimate::kBackwardDifference, VelocityEstimate::kCentralDifference}) {
    const Eigen::MatrixXd rows = BuildTrainingRows({demo}, {.velocity_estimate = estimate});
    REQUIRE(rows.rows() == 4);
    CHECK(rows.leftCols(2) == demo.positions);
    CHECK(rows.rightCols(2) == *demo.velocities);
  }
  // A single sample is enough when nothing has to be differenced.
  Demonstration single;
  single.times = Eigen::VectorXd::Constant(1, 0.0);
  single.positions = Eigen::MatrixXd::Constant(1, 2, 0.5);
  single.velocities = Eigen::MatrixXd::Constant(1, 2, -0.5);
  CHECK(BuildTrainingRows({single}).rows() == 1);
}

TEST_CASE("invalid demonstrations are rejected naming demonstration and sample",
          "[domain][demonstration]") {
  CHECK_THROWS_WITH(BuildTrainingRows({}), Contains("empty"));

  Demonstration bad_times = HandMadeDemo();
  bad_times.times(2) = bad_times.times(1);
  CHECK_THROWS_AS(BuildTrainingRows({HandMadeDemo(), bad_times}), InvalidArgument);
  CHECK_THROWS_WITH(BuildTrainingRows({HandMadeDemo(), bad_times}),
                    Contains("demonstration 1") && Contains("sample 2") &&
                        Contains("strictly increasing"));

  Demonstration decreasing = HandMadeDemo();
  decreasing.times(3) = 1.0;
  CHECK_THROWS_WITH(BuildTrainingRows({decreasing}),
                    Contains("demonstration 0") && Contains("sample 3"));

  Demonstration short_times = HandMadeDemo();
  short_times.times.conservativeResize(3);
  CHECK_THROWS_WITH(BuildTrainingRows({short_times}),
                    Contains("demonstration 0") && Contains("3 times") && Contains("4 position"));

  Demonstration other_dim = HandMadeDemo();
  other_dim.positions.conservativeResize(4, 3);
  other_dim.positions.col(2).setZero();
  CHECK_THROWS_WITH(BuildTrainingRows({HandMadeDemo(), other_dim}),
                    Contains("demonstration 1") && Contains("3 columns"));

  Demonstration bad_velocities = HandMadeDemo();
  bad_velocities.velocities = Eigen::MatrixXd::Zero(3, 2);
  CHECK_THROWS_WITH(BuildTrainingRows({bad_velocities}),
                    Contains("demonstration 0") && Contains("velocities are 3x2"));

  Demonstration too_short;
  too_short.times = Eigen::VectorXd::Constant(1, 0.0);
  too_short.positions = Eigen::MatrixXd::Zero(1, 2);
  CHECK_THROWS_WITH(BuildTrainingRows({HandMadeDemo(), too_short}),
                    Contains("demonstration 1") && Contains("1 samples") &&
                        Contains("at least 2"));

  Demonstration not_finite = HandMadeDemo();
  not_finite.positions(2, 1) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(BuildTrainingRows({not_finite}),
                    Contains("sample 2") && Contains("coordinate 1") && Contains("not finite"));

  Demonstration infinite_time = HandMadeDemo();
  infinite_time.times(3) = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(BuildTrainingRows({infinite_time}),
                    Contains("time of sample 3") && Contains("not finite"));

  Demonstration tiny_step = HandMadeDemo();
  tiny_step.times(1) = std::numeric_limits<double>::denorm_min();
  tiny_step.times(0) = 0.0;
  tiny_step.positions(1, 0) = 1e300;
  CHECK_THROWS_WITH(BuildTrainingRows({tiny_step}), Contains("sample 1") && Contains("overflows"));
}

}  // namespace
}  // namespace boptgmm
