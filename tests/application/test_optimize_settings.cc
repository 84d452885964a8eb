// The field list of OptimizeSettings: the stored configuration it writes and
// reads, and the ranges its flags check.

#include <catch2/catch.hpp>

#include "boptgmm/application/optimize_settings.h"
#include "boptgmm/application/settings_fields.h"
#include "boptgmm/domain/errors.h"

namespace boptgmm {
namespace {

// The configuration every run made with the defaults has stored since the
// first schema, byte for byte: existing databases compare against it when a
// run is continued, so a change here makes them refuse to resume.
const RunConfiguration kStoredDefaults = {
    {"method", "bopt"},
    {"task", "drawer"},
    {"seed", "0"},
    {"episodes", "500"},
    {"eval_episodes", "8"},
    {"deep_eval_episodes", "50"},
    {"target", "none"},
    {"update", "means+eig"},
    {"update.block", "cross"},
    {"update.weight_bound", "0.1"},
    {"update.weight_floor", "1e-04"},
    {"update.mean_bound", "0.05"},
    {"update.means_include_velocity", "false"},
    {"update.velocity_mean_bound", "0.05"},
    {"update.sigma", "0.1"},
    {"strategy", "smac"},
    {"recommendation.confidence", "0.95"},
    {"recommendation.prior_strength", "16"},
    {"online.eval_interval", "5"},
    {"refit.components", "5"},
    {"refit.max_iter", "100"},
    {"refit.tol", "0.001"},
    {"refit.reg_covar", "1e-06"},
    {"refit.n_init", "1"},
    {"refit.velocity_estimate", "backward"},
};

TEST_CASE("the defaults are stored exactly as runs have always stored them",
          "[application][settings]") {
  CHECK(ToConfiguration(OptimizeSettings{}) == kStoredDefaults);
  const OptimizeSettings back = SettingsFromConfiguration(kStoredDefaults);
  CHECK(ToConfiguration(back) == kStoredDefaults);
  CHECK(back.strategy == StrategyKind::kSmac);
  CHECK(back.update.operators.means);
  CHECK(back.update.operators.eig);
  CHECK_FALSE(back.update.operators.weights);
}

TEST_CASE("a stored 'strategy = smac' reads as SMAC with trust-region proposals",
          "[application][settings]") {
  RunConfiguration stored = kStoredDefaults;
  CHECK(SettingsFromConfiguration(stored).strategy == StrategyKind::kSmac);
  stored[15].second = "random";
  CHECK(SettingsFromConfiguration(stored).strategy == StrategyKind::kRandom);
  stored[15].second = "smac-exact";
  CHECK_THROWS_WITH(SettingsFromConfiguration(stored),
                    Catch::Contains("'strategy' = 'smac-exact' is not smac or random"));
}

TEST_CASE("every stored key is read back, and a missing one is named",
          "[application][settings]") {
  for (std::size_t i = 0; i < kStoredDefaults.size(); ++i) {
    RunConfiguration stored = kStoredDefaults;
    stored.erase(stored.begin() + static_cast<std::ptrdiff_t>(i));
    INFO("without " << kStoredDefaults[i].first);
    CHECK_THROWS_WITH(SettingsFromConfiguration(stored),
                      Catch::Contains("key '" + kStoredDefaults[i].first + "' is missing"));
  }
}

TEST_CASE("each field's value is read from its own key", "[application][settings]") {
  // A distinct value per key: a field read from the wrong key, or not at all,
  // shows up as a different configuration.
  RunConfiguration stored = kStoredDefaults;
  const std::map<std::string, std::string> changed = {
      {"method", "online-gmm"},        {"task", "door"},
      {"seed", "18446744073709551615"}, {"episodes", "41"},
      {"eval_episodes", "7"},          {"deep_eval_episodes", "33"},
      {"target", "0.85"},              {"update", "weights+rank1"},
      {"update.block", "state"},       {"update.weight_bound", "0.21"},
      {"update.weight_floor", "0.002"}, {"update.mean_bound", "0.07"},
      {"update.means_include_velocity", "true"}, {"update.velocity_mean_bound", "0.09"},
      {"update.sigma", "0.123456789012345678"},  {"strategy", "random"},
      {"recommendation.confidence", "0.9"},      {"recommendation.prior_strength", "3.5"},
      {"online.eval_interval", "3"},   {"refit.components", "4"},
      {"refit.max_iter", "77"},        {"refit.tol", "0.003"},
      {"refit.reg_covar", "0.001"},    {"refit.n_init", "2"},
      {"refit.velocity_estimate", "central"},
  };
  REQUIRE(changed.size() == stored.size());
  for (auto& [key, value] : stored) value = changed.at(key);
  // 0.123456789012345678 is stored as the shortest text of the same double.
  RunConfiguration expected = stored;
  expected[14].second = "0.12345678901234568";
  CHECK(ToConfiguration(SettingsFromConfiguration(stored)) == expected);
}

TEST_CASE("field ranges read as people write them", "[application][settings]") {
  const FieldInfo count{.flag = "demo-count", .minimum = 1, .maximum = 1000};
  CHECK(count.RangeText() == "in [1, 1000]");
  CHECK(count.InRange(1));
  CHECK(count.InRange(1000));
  CHECK_FALSE(count.InRange(0));
  CHECK_FALSE(count.InRange(1001));
  const FieldInfo open{.minimum = 0, .maximum = 1, .minimum_excluded = true,
                       .maximum_excluded = true};
  CHECK(open.RangeText() == "in (0, 1)");
  CHECK_FALSE(open.InRange(0));
  CHECK_FALSE(open.InRange(1));
  CHECK(open.InRange(0.5));
  CHECK(FieldInfo{.minimum = 0, .minimum_excluded = true}.RangeText() == "> 0");
  CHECK(FieldInfo{.minimum = 1}.RangeText() == ">= 1");
  CHECK(FieldInfo{.minimum = 1e-6}.RangeText() == ">= 1e-06");
}

TEST_CASE("a configuration difference names the flag that sets each key",
          "[application][settings]") {
  RunConfiguration requested = kStoredDefaults;
  requested[4].second = "4";                            // eval_episodes
  requested.emplace_back("base.source", "demos");       // a caller's extra key
  CHECK(DescribeDifference(kStoredDefaults, requested) ==
        "  eval_episodes: stored '8', requested '4' (--eval-episodes)\n"
        "  base.source: stored (absent), requested 'demos'\n");
  RunConfiguration method = kStoredDefaults;
  method[0].second = "online-gmm";
  CHECK(DescribeDifference(kStoredDefaults, method) ==
        "  method: stored 'bopt', requested 'online-gmm'\n");
  CHECK(DescribeDifference(kStoredDefaults, kStoredDefaults).empty());
}

}  // namespace
}  // namespace boptgmm
