// The SuccessSensor contract (tests/contracts/success_sensor_contract.h)
// against the scene sensor and the live sensor on a folder of drawn frames.
// tests/adapters/CMakeLists.txt adds this file to the sensor suite when the
// contract header is in the tree.

#include <memory>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "adapters/temp_dir.h"
#include "boptgmm/adapters/vision/apriltag_sensor.h"
#include "contracts/success_sensor_contract.h"
#include "drawn_tags.h"

namespace boptgmm::testing {
namespace {

std::vector<Observation> ContractEpisode() {
  std::vector<Observation> episode;
  for (int i = 0; i <= 8; ++i) episode.push_back(At(0.015 * i, 0.1 * i));
  return episode;
}

TEST_CASE("The scene sensor keeps the SuccessSensor contract", "[adapters][vision][contract]") {
  static const std::unique_ptr<SuccessSensorFactory> factory = SceneFactory();
  CheckSuccessSensorContract(*factory, {.episode = ContractEpisode(), .seed = 7, .window = 5, .expect_valid = true,
                                        .sample_allocates_nothing = false, .deterministic = true});
}

TEST_CASE("The live sensor keeps the SuccessSensor contract", "[adapters][vision][contract]") {
  // A folder of exactly one window: once Start has measured it every thread
  // is idle, so the allocation count sees Sample alone.
  static const TempDir dir;
  static const std::unique_ptr<SuccessSensorFactory> factory = [] {
    WriteFolder(dir / "frames", std::vector<double>(5, 0.0));
    return MakeAprilTagSensorFactory(LiveConfig("images:" + (dir / "frames").string()));
  }();
  CheckSuccessSensorContract(*factory, {.episode = ContractEpisode(), .seed = 7, .window = 5, .expect_valid = true,
                                        .sample_allocates_nothing = true, .deterministic = false});
}

}  // namespace
}  // namespace boptgmm::testing
