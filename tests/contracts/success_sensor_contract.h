#pragma once
// The SuccessSensor contract: what every implementation (the scripted fake,
// the AprilTag sensors on a live camera, a recording or a rendered scene)
// must show through the port alone, as
// application/include/boptgmm/application/ports/success_sensor.h promises it.
//
// Use inside a TEST_CASE:
//   TEST_CASE("The scene sensor keeps the SuccessSensor contract", "[adapters][vision]") {
//     CheckSuccessSensorContract(*factory, {.episode = observations, .window = 5});
//   }
// Each promise is a SECTION, so Catch2 reruns the TEST_CASE body once per
// promise; the factory may be shared by all of them. The suite links
// boptgmm_allocation_counter (Sample is checked to allocate nothing when
// the options say it must not).

#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "boptgmm/application/ports/environment.h"
#include "boptgmm/application/ports/success_sensor.h"
#include "boptgmm/domain/bits.h"
#include "boptgmm/domain/errors.h"
#include "support/allocation_counter.h"

namespace boptgmm::testing {

/// What the suite needs to know about a sensor beyond the port.
struct SuccessSensorContractOptions {
  /// The observations of one episode the sensor can measure (the first is
  /// the one after the reset, given to Start; the last is given to Finish;
  /// all of them to Sample in between). At least two.
  std::vector<Observation> episode;
  /// The seed given to Start.
  std::uint64_t seed = 7;
  /// The sensor's window: a measurement is the median of at most this many
  /// frames.
  int window = 1;
  /// Whether Start and Finish must be valid on `episode` (tags in view):
  /// then the valid path is checked for certain, not only when it happens.
  bool expect_valid = true;
  /// Whether Sample must allocate nothing (a live camera, the fake); false
  /// for a sensor that renders its frames in Sample.
  bool sample_allocates_nothing = true;
  /// Whether two sensors given the same observations measure the same bits
  /// (a rendered scene, the fake); false for a live camera.
  bool deterministic = true;
};

namespace contract {

inline bool SameMeasurement(const SuccessMeasurement& a, const SuccessMeasurement& b) {
  return a.valid == b.valid && BitEqual(a.progress, b.progress) && a.problem == b.problem &&
         a.frames == b.frames && BitEqual(a.time, b.time);
}

// What every measurement promises, valid or not.
inline void CheckMeasurement(const SuccessSensor& sensor, const SuccessMeasurement& m,
                             int window, const std::string& where) {
  INFO(where << ": valid " << m.valid << ", progress " << m.progress << ", problem "
             << ToString(m.problem) << ", frames " << m.frames << ", time " << m.time);
  CHECK(m.frames >= 0);
  CHECK(m.frames <= window);
  CHECK(std::isfinite(m.time));
  CHECK_FALSE(sensor.Explain(m).empty());
  if (m.valid) {
    CHECK(std::isfinite(m.progress));
    CHECK(m.problem == SensingProblem::kNone);
    CHECK(m.frames >= 1);
  } else {
    CHECK(m.problem != SensingProblem::kNone);
  }
}

// Start, every Sample, Finish over `episode`; the measurements in order.
inline std::vector<SuccessMeasurement> MeasureEpisode(SuccessSensor& sensor,
                                                      const SuccessSensorContractOptions& options) {
  std::vector<SuccessMeasurement> measured;
  measured.push_back(sensor.Start(options.seed, options.episode.front()));
  for (std::size_t i = 1; i + 1 < options.episode.size(); ++i) {
    measured.push_back(sensor.Sample(options.episode[i]));
  }
  measured.push_back(sensor.Finish(options.episode.back()));
  return measured;
}

}  // namespace contract

/// The SuccessSensor contract; call inside a TEST_CASE (see the file comment).
inline void CheckSuccessSensorContract(const SuccessSensorFactory& factory,
                                       const SuccessSensorContractOptions& options) {
  using namespace contract;
  REQUIRE(options.episode.size() >= 2);
  REQUIRE(options.window >= 1);

  SECTION("the factory's and the sensor's info are valid and the same") {
    std::string why;
    CHECK(factory.info().IsValid(&why));
    INFO(why);
    const std::unique_ptr<SuccessSensor> sensor = factory.Create(0);
    REQUIRE(sensor != nullptr);
    const SuccessSensorInfo& info = sensor->info();
    CHECK(info.IsValid(&why));
    CHECK(info.name == factory.info().name);
    CHECK(info.progress_unit == factory.info().progress_unit);
    CHECK(BitEqual(info.success_threshold, factory.info().success_threshold));
    CHECK(BitEqual(info.grace_period.count(), factory.info().grace_period.count()));
    CHECK(info.sample_every_steps == factory.info().sample_every_steps);
    CHECK((info.progress_unit == "m" || info.progress_unit == "rad"));
  }

  SECTION("a negative cell is refused") {
    CHECK_THROWS_AS(factory.Create(-1), InvalidArgument);
  }

  SECTION("Sample before Start is invalid (no frame) and explained") {
    const std::unique_ptr<SuccessSensor> sensor = factory.Create(0);
    const SuccessMeasurement m = sensor->Sample(options.episode.front());
    CHECK_FALSE(m.valid);
    CHECK(m.problem == SensingProblem::kNoFrame);
    CheckMeasurement(*sensor, m, options.window, "Sample before Start");
  }

  SECTION("Start, Sample and Finish measure an episode within the window") {
    const std::unique_ptr<SuccessSensor> sensor = factory.Create(0);
    const std::vector<SuccessMeasurement> measured = MeasureEpisode(*sensor, options);
    for (std::size_t i = 0; i < measured.size(); ++i) {
      CheckMeasurement(*sensor, measured[i], options.window,
                       i == 0 ? std::string("Start")
                              : i + 1 == measured.size() ? std::string("Finish")
                                                         : "Sample " + std::to_string(i));
    }
    if (options.expect_valid) {
      CHECK(measured.front().valid);
      CHECK(measured.back().valid);
    }
    // Valid samples come from frames in capture order.
    double last_time = -1e300;
    for (std::size_t i = 1; i + 1 < measured.size(); ++i) {
      if (!measured[i].valid) continue;
      CHECK(measured[i].time >= last_time);
      last_time = measured[i].time;
    }
  }

  SECTION("one sensor measures episode after episode") {
    const std::unique_ptr<SuccessSensor> sensor = factory.Create(0);
    const std::vector<SuccessMeasurement> first = MeasureEpisode(*sensor, options);
    const std::vector<SuccessMeasurement> second = MeasureEpisode(*sensor, options);
    REQUIRE(second.size() == first.size());
    if (options.expect_valid) {
      CHECK(second.front().valid);
      CHECK(second.back().valid);
    }
    if (options.deterministic) {
      for (std::size_t i = 0; i < first.size(); ++i) {
        INFO("measurement " << i);
        CHECK(SameMeasurement(first[i], second[i]));
      }
    }
  }

  if (options.deterministic) {
    SECTION("sensors of different cells measure the same observations alike") {
      const std::unique_ptr<SuccessSensor> a = factory.Create(0);
      const std::unique_ptr<SuccessSensor> b = factory.Create(1);
      const std::vector<SuccessMeasurement> from_a = MeasureEpisode(*a, options);
      const std::vector<SuccessMeasurement> from_b = MeasureEpisode(*b, options);
      REQUIRE(from_a.size() == from_b.size());
      for (std::size_t i = 0; i < from_a.size(); ++i) {
        INFO("measurement " << i);
        CHECK(SameMeasurement(from_a[i], from_b[i]));
      }
    }
  }

  if (options.sample_allocates_nothing) {
    SECTION("Sample allocates nothing") {
      const std::unique_ptr<SuccessSensor> sensor = factory.Create(0);
      REQUIRE_NOTHROW(sensor->Start(options.seed, options.episode.front()));
      std::int64_t allocations = 0;
      {
        ScopedAllocationCount count;
        for (std::size_t i = 1; i < options.episode.size(); ++i) {
          const SuccessMeasurement m = sensor->Sample(options.episode[i]);
          KeepAlive(&m);
        }
        count.Stop();
        allocations = count.count();
      }
      INFO((options.episode.size() - 1) << " samples");
      CHECK(allocations == 0);
      (void)sensor->Finish(options.episode.back());
    }
  }
}

}  // namespace boptgmm::testing
