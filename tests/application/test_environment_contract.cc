// The Environment contract against the point-mass fake that the use-case
// tests run on (the MuJoCo tasks run it in tests/adapters/test_mujoco.cc).

#include <catch2/catch.hpp>

#include "boptgmm/domain/random.h"
#include "contracts/environment_contract.h"
#include "fake_environment.h"

namespace boptgmm {
namespace {

TEST_CASE("The point-mass fake keeps the Environment contract", "[application][contract]") {
  const testing::PointMassFactory factory({
      .horizon = 50,
      .start = [](RandomEngine& rng) {
        return Eigen::Vector3d(0.5 * UniformUnit(rng), UniformUnit(rng), 0.0);
      },
      .outside = [](const Eigen::Vector3d& p) { return p.norm() > 10.0; },
  });
  testing::CheckEnvironmentContract(factory, {.moving_command = Eigen::Vector3d(0.2, 0.1, -0.1),
                                              .moving_steps = 20});
}

}  // namespace
}  // namespace boptgmm
