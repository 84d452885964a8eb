// Contract suites: every implementation of a port, fake or real, behaves the
// same way through the port's interface.

#include <functional>
#include <memory>

#include <catch2/catch.hpp>

#include "adapters/temp_dir.h"
#include "application/fakes.h"
#include "boptgmm/adapters/files/demo_csv.h"
#include "boptgmm/adapters/files/policy_json.h"
#include "boptgmm/adapters/synthetic/synthetic_demos.h"

namespace boptgmm {
namespace {

using testing::MakeDocument;
using testing::MakeLinearGmm;
using testing::SameDocument;

void CheckPolicyStoreContract(PolicyStore& store) {
  // Nothing stored yet: an outside error, not a crash or a default document.
  CHECK_THROWS_AS(store.Load(), ExternalError);
  const PolicyDocument first = MakeDocument(MakeLinearGmm(3, {-1.0, -0.5, -2.0}));
  store.Save(first);
  CHECK(SameDocument(store.Load(), first));
  CHECK(SameDocument(store.Load(), first));  // loading does not consume
  const PolicyDocument second = MakeDocument(MakeLinearGmm(2, {-0.1}));
  store.Save(second);
  CHECK(SameDocument(store.Load(), second));
  CHECK_FALSE(store.Describe().empty());
}

TEST_CASE("PolicyStore contract", "[adapters][contract][policy_store]") {
  SECTION("in-memory fake") {
    testing::InMemoryPolicyStore store;
    CheckPolicyStoreContract(store);
  }
  SECTION("JSON file") {
    testing::TempDir dir;
    const auto store = MakeJsonPolicyStore({.path = dir / "policy.json"});
    CheckPolicyStoreContract(*store);
  }
}

void CheckDemoSourceContract(DemoSource& source, std::size_t expected_count) {
  const std::vector<Demonstration> demos = source.Load();
  REQUIRE(demos.size() == expected_count);
  for (const Demonstration& demo : demos) {
    CHECK(demo.positions.cols() == demos.front().positions.cols());
    CHECK(demo.positions.rows() == demo.times.size());
    CHECK(demo.times.size() >= 2);
    CHECK(demo.positions.allFinite());
  }
  // Loading twice gives the same data.
  const std::vector<Demonstration> again = source.Load();
  REQUIRE(again.size() == demos.size());
  for (std::size_t i = 0; i < demos.size(); ++i) {
    CHECK(again[i].times == demos[i].times);
    CHECK(again[i].positions == demos[i].positions);
  }
  CHECK_FALSE(source.Describe().empty());
}

TEST_CASE("DemoSource contract", "[adapters][contract][demo_source]") {
  SyntheticDemoConfig config;
  config.num_demos = 4;
  const auto synthetic = MakeSyntheticDemoSource(config);
  SECTION("synthetic") { CheckDemoSourceContract(*synthetic, 4); }
  SECTION("fake") {
    testing::FakeDemoSource fake(synthetic->Load());
    CheckDemoSourceContract(fake, 4);
  }
  SECTION("CSV file, written by the CSV sink") {
    testing::TempDir dir;
    MakeDemoCsvWriter({.path = dir / "demos.csv"})->Save(synthetic->Load());
    const auto csv = MakeDemoCsvReader({.path = dir / "demos.csv"});
    CheckDemoSourceContract(*csv, 4);
  }
}

}  // namespace
}  // namespace boptgmm
