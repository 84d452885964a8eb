// CompareWithJoint: a success sensor's verdicts against the environment's
// joint, as evaluate reports them for a rehearsal — and nothing compared
// where a robot has no joint reading.

#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>

#include "boptgmm/application/sensor_agreement.h"

namespace boptgmm {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

EpisodeOutcome Outcome(EpisodeStatus reason, double joint, double measured) {
  EpisodeOutcome outcome;
  outcome.reason = reason;
  outcome.final_progress = joint;
  outcome.measured_progress = measured;
  return outcome;
}

}  // namespace

TEST_CASE("CompareWithJoint counts agreement, both kinds of disagreement and the errors",
          "[application][sensing]") {
  // Threshold 0.18 m.
  const EvaluationSummary summary = Summarise({
      Outcome(EpisodeStatus::kSuccess, 0.190, 0.1905),  // agrees: success
      Outcome(EpisodeStatus::kHorizon, 0.050, 0.0490),  // agrees: failure
      Outcome(EpisodeStatus::kSuccess, 0.170, 0.1810),  // false success
      Outcome(EpisodeStatus::kAborted, 0.300, 0.1000),  // aborted: not judged
      Outcome(EpisodeStatus::kHorizon, 0.185, 0.1790),  // missed success
      Outcome(EpisodeStatus::kSimulationError, 0.2, 0.2),  // not judged
      Outcome(EpisodeStatus::kHorizon, 0.100, kNaN),    // no sensor reading: not judged
  });
  const SensorAgreement a = CompareWithJoint(summary, 0.18);
  CHECK(a.judged == 4);
  CHECK(a.compared == 4);
  CHECK(a.without_joint == 0);
  CHECK(a.agree == 2);
  CHECK(a.false_successes == 1);
  CHECK(a.missed_successes == 1);
  CHECK(a.disagreements == std::vector<std::size_t>{2, 4});
  REQUIRE(a.errors.size() == 4);
  CHECK(a.errors[2] == Approx(0.011));
  CHECK(a.errors[3] == Approx(-0.006));
  // Errors 0.0005, -0.001, 0.011, -0.006: median -0.00025; |e| p95 and max 0.011, p50 0.001.
  CHECK(a.ErrorMedian() == Approx(-0.00025));
  CHECK(a.AbsErrorQuantile(0.95) == Approx(0.011));
  CHECK(a.AbsErrorQuantile(1.0) == Approx(0.011));
  CHECK(a.AbsErrorQuantile(0.5) == Approx(0.001));
}

TEST_CASE("CompareWithJoint compares nothing for a robot that reports no joint progress",
          "[application][sensing]") {
  // A real cell: the robot's progress is NaN; the sensor alone decides.
  const EvaluationSummary summary = Summarise({
      Outcome(EpisodeStatus::kSuccess, kNaN, 0.19),
      Outcome(EpisodeStatus::kHorizon, kNaN, 0.02),
      Outcome(EpisodeStatus::kSuccess, 0.19, 0.19),  // one with a reading is compared
  });
  const SensorAgreement a = CompareWithJoint(summary, 0.18);
  CHECK(a.judged == 3);
  CHECK(a.without_joint == 2);
  CHECK(a.compared == 1);
  CHECK(a.agree == 1);
  CHECK(a.false_successes == 0);
  CHECK(a.disagreements.empty());
  CHECK(a.errors == std::vector<double>{0.0});

  const SensorAgreement none = CompareWithJoint(Summarise({Outcome(EpisodeStatus::kSuccess, kNaN, 0.2)}), 0.18);
  CHECK(none.compared == 0);
  CHECK(none.errors.empty());
  CHECK(std::isnan(none.ErrorMedian()));
  CHECK(std::isnan(none.AbsErrorQuantile(0.95)));
}

}  // namespace boptgmm
