// The fit, inspect and predict use-cases against the in-memory fakes.

#include <cmath>
#include <limits>

#include <catch2/catch.hpp>

#include "application/fakes.h"
#include "boptgmm/application/fit_policy.h"
#include "boptgmm/application/inspect_policy.h"
#include "boptgmm/application/predict_velocities.h"
#include "boptgmm/domain/em.h"
#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/gmr.h"
#include "boptgmm/domain/random.h"

namespace boptgmm {
namespace {

using testing::FakeDemoSink;
using testing::FakeDemoSource;
using testing::FakePointSource;
using testing::InMemoryPolicyStore;
using testing::MakeLinearGmm;
using testing::RecordingVelocitySink;

// Noisy exponential approaches s(t) = s0·exp(−t) sampled at 30 Hz.
std::vector<Demonstration> MakeDemos(int count, int samples, std::uint64_t seed) {
  RandomEngine rng(seed);
  std::vector<Demonstration> demos;
  for (int d = 0; d < count; ++d) {
    Demonstration demo;
    demo.times.resize(samples);
    demo.positions.resize(samples, 3);
    const Eigen::Vector3d start(0.2 + 0.1 * UniformUnit(rng), 0.1 * UniformUnit(rng) - 0.05,
                                0.1 + 0.05 * UniformUnit(rng));
    for (int i = 0; i < samples; ++i) {
      const double t = i / 30.0;
      demo.times(i) = t;
      for (int c = 0; c < 3; ++c) {
        demo.positions(i, c) = start(c) * std::exp(-t) + 1e-4 * StandardNormal(rng);
      }
    }
    demos.push_back(demo);
  }
  return demos;
}

FitPolicyOptions SmallFit(std::uint64_t seed) {
  FitPolicyOptions options;
  options.em.num_components = 3;
  options.em.n_init = 2;
  options.seed = seed;
  return options;
}

Provenance CallerProvenance() {
  Provenance provenance;
  provenance.software_version = "1.2.3";
  provenance.created_utc = "2030-01-02T03:04:05.006Z";
  provenance.demo_file = "overwritten by the use-case";
  provenance.seed = 999;
  provenance.command = "bopt-gmm fit --components 3";
  return provenance;
}

TEST_CASE("FitPolicy equals BuildTrainingRows + FitGmm with the seed, and stores it",
          "[application][fit]") {
  const std::vector<Demonstration> demos = MakeDemos(4, 60, 11);
  FakeDemoSource source(demos, "four-demos.csv");
  InMemoryPolicyStore store;
  const FitPolicyOptions options = SmallFit(42);

  const FitPolicyResult result = FitPolicy(source, store).Run(options, CallerProvenance());

  // The same computation done by hand, bit for bit.
  const Eigen::MatrixXd rows = BuildTrainingRows(demos, options.training_rows);
  RandomEngine rng(42);
  const EmResult expected = FitGmm(rows, 3, options.em, rng);
  CHECK(result.document.gmm == expected.gmm);
  CHECK(result.summary().iterations == expected.summary.iterations);
  CHECK(result.summary().converged == expected.summary.converged);
  CHECK(result.summary().mean_log_likelihood == expected.summary.mean_log_likelihood);
  CHECK(result.summary().bic == expected.summary.bic);

  // The fit record and provenance.
  CHECK(result.document.fit.num_demonstrations == 4);
  CHECK(result.document.fit.num_samples == 4 * 59);  // backward differences drop one per demo
  CHECK(result.document.fit.options.num_components == 3);
  CHECK(result.document.fit.options.n_init == 2);
  CHECK(result.document.provenance.demo_file == "four-demos.csv");
  CHECK(result.document.provenance.seed == 42);
  CHECK(result.document.provenance.software_version == "1.2.3");
  CHECK(result.document.provenance.created_utc == "2030-01-02T03:04:05.006Z");
  CHECK(result.document.provenance.command == "bopt-gmm fit --components 3");

  // Stored once, exactly what was returned.
  CHECK(source.load_count == 1);
  REQUIRE(store.save_count == 1);
  CHECK(testing::SameDocument(*store.document, result.document));
}

TEST_CASE("FitPolicy is deterministic and honours the velocity estimate",
          "[application][fit]") {
  const std::vector<Demonstration> demos = MakeDemos(3, 40, 5);
  FakeDemoSource source(demos);
  InMemoryPolicyStore store_a;
  InMemoryPolicyStore store_b;
  const FitPolicyResult a = FitPolicy(source, store_a).Run(SmallFit(7), CallerProvenance());
  const FitPolicyResult b = FitPolicy(source, store_b).Run(SmallFit(7), CallerProvenance());
  CHECK(a.document.gmm == b.document.gmm);
  CHECK(a.summary().log_likelihood_trace == b.summary().log_likelihood_trace);

  FitPolicyOptions central = SmallFit(7);
  central.training_rows.velocity_estimate = VelocityEstimate::kCentralDifference;
  InMemoryPolicyStore store_c;
  const FitPolicyResult c = FitPolicy(source, store_c).Run(central, CallerProvenance());
  CHECK(c.document.fit.num_samples == 3 * 40);  // central differences keep every sample
  CHECK(c.document.fit.training_rows.velocity_estimate == VelocityEstimate::kCentralDifference);
}

TEST_CASE("FitPolicy rejects invalid options before loading anything",
          "[application][fit]") {
  FakeDemoSource source(MakeDemos(2, 20, 1));
  InMemoryPolicyStore store;
  FitPolicyOptions options = SmallFit(0);
  options.em.num_components = 0;
  CHECK_THROWS_AS(FitPolicy(source, store).Run(options, CallerProvenance()), InvalidArgument);
  CHECK(source.load_count == 0);
  CHECK(store.save_count == 0);
}

TEST_CASE("FitPolicy lets the ports' ExternalErrors through unchanged", "[application][fit]") {
  SECTION("the demo source fails") {
    FakeDemoSource source(MakeDemos(2, 20, 1));
    source.failure = "robot.csv: line 3, column 2 (t): broken";
    InMemoryPolicyStore store;
    CHECK_THROWS_MATCHES(FitPolicy(source, store).Run(SmallFit(0), CallerProvenance()),
                         ExternalError,
                         Catch::Matchers::Message("robot.csv: line 3, column 2 (t): broken"));
    CHECK(store.save_count == 0);
  }
  SECTION("the source is empty") {
    FakeDemoSource source({}, "empty.csv");
    InMemoryPolicyStore store;
    CHECK_THROWS_MATCHES(FitPolicy(source, store).Run(SmallFit(0), CallerProvenance()),
                         ExternalError,
                         Catch::Matchers::Message("empty.csv: contains no demonstrations"));
  }
  SECTION("the store fails") {
    FakeDemoSource source(MakeDemos(2, 20, 1));
    InMemoryPolicyStore store;
    store.save_failure = "policy.json: cannot write: disk full";
    CHECK_THROWS_MATCHES(FitPolicy(source, store).Run(SmallFit(0), CallerProvenance()),
                         ExternalError,
                         Catch::Matchers::Message("policy.json: cannot write: disk full"));
  }
}

TEST_CASE("FitPolicy says when the demos give fewer rows than components",
          "[application][fit]") {
  FakeDemoSource source(MakeDemos(1, 3, 1), "tiny.csv");  // 2 rows after differencing
  InMemoryPolicyStore store;
  CHECK_THROWS_MATCHES(
      FitPolicy(source, store).Run(SmallFit(0), CallerProvenance()), InvalidArgument,
      testing::MessageContains("tiny.csv gives 2 training rows, fewer than the 3 components"));
}

TEST_CASE("InspectPolicy reports stability per component", "[application][inspect]") {
  InMemoryPolicyStore store;
  SECTION("all gains negative: stable, max eigenvalue of A + A^T is 2 * gain") {
    store.document = testing::MakeDocument(MakeLinearGmm(2, {-1.0, -0.5, -2.0}));
    const PolicyInspection inspection = InspectPolicy(store).Run();
    REQUIRE(inspection.stability.components.size() == 3);
    CHECK(inspection.stability.all_negative_definite);
    CHECK(inspection.stability.components[0].max_symmetric_eigenvalue == Approx(-2.0));
    CHECK(inspection.stability.components[1].max_symmetric_eigenvalue == Approx(-1.0));
    CHECK(inspection.stability.components[2].max_symmetric_eigenvalue == Approx(-4.0));
    CHECK(inspection.document.gmm == store.document->gmm);
  }
  SECTION("one positive gain: that component is flagged") {
    store.document = testing::MakeDocument(MakeLinearGmm(2, {-1.0, 0.25, -2.0}));
    const PolicyInspection inspection = InspectPolicy(store).Run();
    CHECK_FALSE(inspection.stability.all_negative_definite);
    CHECK(inspection.stability.components[0].negative_definite);
    CHECK_FALSE(inspection.stability.components[1].negative_definite);
    CHECK(inspection.stability.components[1].max_symmetric_eigenvalue == Approx(0.5));
    CHECK(inspection.stability.components[2].negative_definite);
  }
  SECTION("nothing stored: the store's error passes through") {
    CHECK_THROWS_AS(InspectPolicy(store).Run(), ExternalError);
  }
}

TEST_CASE("PredictVelocities evaluates the stored policy at every point, bit for bit",
          "[application][predict]") {
  InMemoryPolicyStore store;
  store.document = testing::MakeDocument(MakeLinearGmm(3, {-1.0, -0.5, -2.0}));
  Eigen::MatrixXd points(4, 3);
  points << 0.1, 0.2, 0.3,  //
      0.0, 0.0, 0.0,        //
      -0.5, 0.25, 1.0,      //
      10.0, -10.0, 5.0;     // far from every component
  FakePointSource source(points);
  RecordingVelocitySink sink;

  const PredictionSummary summary = PredictVelocities(store, source, sink).Run();

  CHECK(summary.num_points == 4);
  CHECK(source.requested_state_dim == 3);
  REQUIRE(sink.written.has_value());
  REQUIRE(sink.written->rows() == 4);
  REQUIRE(sink.written->cols() == 3);
  const GmrPolicy policy(store.document->gmm);
  for (int i = 0; i < 4; ++i) {
    const Eigen::VectorXd expected = policy.Evaluate(Eigen::VectorXd(points.row(i).transpose()));
    for (int c = 0; c < 3; ++c) CHECK((*sink.written)(i, c) == expected(c));
  }
  // At s = 0 every component's A s + b is b = 0 here (means lie on ṡ = gain·s).
  CHECK(sink.written->row(1).cwiseAbs().maxCoeff() < 1e-12);
}

TEST_CASE("PredictVelocities handles zero points and rejects bad ones",
          "[application][predict]") {
  InMemoryPolicyStore store;
  store.document = testing::MakeDocument(MakeLinearGmm(2, {-1.0, -0.5, -2.0}));
  SECTION("no points: an empty table is written") {
    FakePointSource source(Eigen::MatrixXd(0, 2));
    RecordingVelocitySink sink;
    CHECK(PredictVelocities(store, source, sink).Run().num_points == 0);
    REQUIRE(sink.written.has_value());
    CHECK(sink.written->rows() == 0);
  }
  SECTION("a non-finite point names its row") {
    Eigen::MatrixXd points(2, 2);
    points << 0.1, 0.2, std::numeric_limits<double>::quiet_NaN(), 0.0;
    FakePointSource source(points);
    RecordingVelocitySink sink;
    CHECK_THROWS_MATCHES(PredictVelocities(store, source, sink).Run(), InvalidArgument,
                         testing::MessageContains("point 1 is not finite"));
    CHECK_FALSE(sink.written.has_value());
  }
  SECTION("an adapter returning the wrong number of columns is caught at the port") {
    FakePointSource source(Eigen::MatrixXd::Zero(2, 3));
    RecordingVelocitySink sink;
    CHECK_THROWS_MATCHES(PredictVelocities(store, source, sink).Run(), InvalidArgument,
                         testing::MessageContains("adapter returned 3 columns for state_dim 2"));
  }
}

TEST_CASE("DemoSink::Save checks the demonstrations agree in shape", "[application][ports]") {
  FakeDemoSink sink;
  std::vector<Demonstration> demos = MakeDemos(2, 5, 3);
  SECTION("consistent demos are passed on") {
    sink.Save(demos);
    REQUIRE(sink.saved.has_value());
    CHECK(sink.saved->size() == 2);
  }
  SECTION("empty") {
    CHECK_THROWS_AS(sink.Save({}), InvalidArgument);
  }
  SECTION("velocities on one demo only") {
    demos[1].velocities = Eigen::MatrixXd::Zero(5, 3);
    CHECK_THROWS_MATCHES(sink.Save(demos), InvalidArgument,
                         testing::MessageContains("demonstration 1 has velocities"));
    CHECK_FALSE(sink.saved.has_value());
  }
  SECTION("times and positions disagree") {
    demos[0].times.resize(4);
    CHECK_THROWS_MATCHES(sink.Save(demos), InvalidArgument,
                         testing::MessageContains("demonstration 0 has 4 times but 5"));
  }
}

}  // namespace
}  // namespace boptgmm
