// The synthetic demonstration source: determinism and the promised shape of
// the motions.

#include <cmath>

#include <catch2/catch.hpp>

#include "application/fakes.h"
#include "boptgmm/adapters/synthetic/synthetic_demos.h"
#include "boptgmm/domain/errors.h"

namespace boptgmm {
namespace {

bool SameDemos(const std::vector<Demonstration>& a, const std::vector<Demonstration>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].times.size() != b[i].times.size() || a[i].times != b[i].times ||
        a[i].positions != b[i].positions) {
      return false;
    }
  }
  return true;
}

TEST_CASE("synthetic demos are bit-identical for a seed and differ across seeds",
          "[adapters][synthetic]") {
  SyntheticDemoConfig config;
  config.seed = 17;
  const auto source = MakeSyntheticDemoSource(config);
  const std::vector<Demonstration> first = source->Load();
  CHECK(SameDemos(first, source->Load()));
  CHECK(SameDemos(first, MakeSyntheticDemoSource(config)->Load()));

  config.seed = 18;
  CHECK_FALSE(SameDemos(first, MakeSyntheticDemoSource(config)->Load()));

  // Demo i has its own stream: more demos leave the first ones unchanged.
  config.seed = 17;
  config.num_demos = 15;
  const std::vector<Demonstration> more = MakeSyntheticDemoSource(config)->Load();
  REQUIRE(more.size() == 15);
  CHECK(SameDemos(first, std::vector<Demonstration>(more.begin(), more.begin() + 10)));
  CHECK(MakeSyntheticDemoSource(config)->Describe() == "synthetic(demos=15, seed=17)");
}

TEST_CASE("synthetic demos are 30 Hz reaching motions from the box to the origin",
          "[adapters][synthetic]") {
  // Without jitter the shape checks below are exact; jitter is checked apart.
  SyntheticDemoConfig config;
  config.jitter_m = 0.0;
  const std::vector<Demonstration> demos = MakeSyntheticDemoSource(config)->Load();
  REQUIRE(demos.size() == 10);
  for (const Demonstration& demo : demos) {
    const Eigen::Index n = demo.times.size();
    REQUIRE(demo.positions.rows() == n);
    REQUIRE(demo.positions.cols() == 3);
    CHECK_FALSE(demo.velocities.has_value());
    // 30 Hz, 2.5-3.5 s.
    CHECK(demo.times(0) == 0.0);
    CHECK(demo.times(1) == Approx(1.0 / 30.0));
    CHECK(demo.times(n - 1) >= 2.5 - 1.0 / 60.0);
    CHECK(demo.times(n - 1) <= 3.5 + 1.0 / 60.0);
    // Starts in the box, ends at the origin.
    const Eigen::Vector3d start = demo.positions.row(0).transpose();
    CHECK(((start - config.start_box_min).array() >= 0.0).all());
    CHECK(((config.start_box_max - start).array() >= 0.0).all());
    CHECK(demo.positions.row(n - 1).norm() < 1e-15);
    // Already moving at the start, at rest at the end, fastest in between.
    const auto speed = [&](Eigen::Index i) {
      return (demo.positions.row(i + 1) - demo.positions.row(i)).norm() * 30.0;
    };
    double peak = 0.0;
    for (Eigen::Index i = 0; i + 1 < n; ++i) peak = std::max(peak, speed(i));
    CHECK(speed(0) > 0.2 * peak);
    CHECK(speed(n - 2) < 0.05 * peak);
    // The last part of the path comes in along +x (the approach axis).
    const Eigen::Vector3d near_end = demo.positions.row(n - 6).transpose();
    CHECK(near_end.x() > 0.0);
    CHECK(std::abs(near_end.y()) < 0.5 * near_end.x());
    CHECK(std::abs(near_end.z()) < 0.5 * near_end.x());
  }
}

TEST_CASE("synthetic jitter has the configured size", "[adapters][synthetic]") {
  SyntheticDemoConfig smooth;
  smooth.jitter_m = 0.0;
  const SyntheticDemoConfig jittery;  // 0.2 mm by default
  const std::vector<Demonstration> a = MakeSyntheticDemoSource(smooth)->Load();
  const std::vector<Demonstration> b = MakeSyntheticDemoSource(jittery)->Load();
  double sum_squares = 0.0;
  Eigen::Index count = 0;
  for (std::size_t d = 0; d < a.size(); ++d) {
    const Eigen::MatrixXd noise = b[d].positions - a[d].positions;
    sum_squares += noise.squaredNorm();
    count += noise.size();
  }
  // ~2800 draws: the sample standard deviation is within a few percent.
  CHECK(std::sqrt(sum_squares / static_cast<double>(count)) == Approx(2e-4).epsilon(0.05));
}

TEST_CASE("synthetic config validation names the bad field", "[adapters][synthetic]") {
  std::string why;
  SyntheticDemoConfig config;
  CHECK(config.IsValid(&why));
  config.num_demos = 0;
  CHECK_FALSE(config.IsValid(&why));
  CHECK(why == "num_demos must be >= 1, got 0");
  CHECK_THROWS_MATCHES(MakeSyntheticDemoSource(config), InvalidArgument,
                       testing::MessageContains("SyntheticDemoConfig: num_demos must be >= 1"));
  config = SyntheticDemoConfig{};
  config.min_duration_s = 4.0;
  CHECK_FALSE(config.IsValid(&why));
  CHECK(why.find("min_duration_s <= max_duration_s") != std::string::npos);
  config = SyntheticDemoConfig{};
  config.start_phase = 1.0;
  CHECK_FALSE(config.IsValid(&why));
  CHECK(why == "start_phase must be in [0, 1), got 1");
}

}  // namespace
}  // namespace boptgmm
