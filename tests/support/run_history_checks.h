#pragma once
// Checks that two stored runs agree in everything a resume must reproduce:
// trials, deep evaluations and episodes, bit for bit. Wall times, statuses
// of the run and timestamps are left out (they differ between processes).

#include <Eigen/Core>
#include <catch2/catch.hpp>

#include "boptgmm/application/ports/trial_store.h"
#include "boptgmm/domain/bits.h"

namespace boptgmm::testing {

inline void RequireSameOutcomes(const RunHistory& a, const RunHistory& b) {
  REQUIRE(a.trials.size() == b.trials.size());
  for (std::size_t i = 0; i < a.trials.size(); ++i) {
    INFO("trial " << i);
    CHECK(a.trials[i].number == b.trials[i].number);
    CHECK(BitEqual(a.trials[i].update, b.trials[i].update));
    CHECK(a.trials[i].status == b.trials[i].status);
    CHECK(a.trials[i].successes == b.trials[i].successes);
    CHECK(BitEqual(a.trials[i].cost, b.trials[i].cost));
  }
  REQUIRE(a.evaluations.size() == b.evaluations.size());
  for (std::size_t i = 0; i < a.evaluations.size(); ++i) {
    INFO("evaluation " << i);
    CHECK(a.evaluations[i].trial == b.evaluations[i].trial);
    CHECK(BitEqual(a.evaluations[i].update, b.evaluations[i].update));
    CHECK(a.evaluations[i].training_episodes == b.evaluations[i].training_episodes);
    CHECK(a.evaluations[i].successes == b.evaluations[i].successes);
    CHECK(a.evaluations[i].status == b.evaluations[i].status);
  }
  REQUIRE(a.episodes.size() == b.episodes.size());
  for (std::size_t i = 0; i < a.episodes.size(); ++i) {
    INFO("episode " << i);
    CHECK(a.episodes[i].set == b.episodes[i].set);
    CHECK(a.episodes[i].owner == b.episodes[i].owner);
    CHECK(a.episodes[i].index == b.episodes[i].index);
    CHECK(a.episodes[i].seed == b.episodes[i].seed);
    CHECK(a.episodes[i].reason == b.episodes[i].reason);
    CHECK(a.episodes[i].steps == b.episodes[i].steps);
    CHECK(BitEqual(a.episodes[i].final_progress, b.episodes[i].final_progress));
    CHECK(BitEqual(a.episodes[i].measured_progress, b.episodes[i].measured_progress));
    CHECK(BitEqual(a.episodes[i].positions, b.episodes[i].positions));
  }
  REQUIRE(a.run.definition.base_policy.has_value());
  REQUIRE(b.run.definition.base_policy.has_value());
  CHECK(BitEqual(a.run.definition.base_policy->weights(), b.run.definition.base_policy->weights()));
}

}  // namespace boptgmm::testing
