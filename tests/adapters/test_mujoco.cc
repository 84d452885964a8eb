// The MuJoCo tasks behind the Environment port: demonstrators, end reasons,
// success detection, randomisation, model errors, determinism and faults.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "boptgmm/adapters/mujoco/mujoco_tasks.h"
#include "boptgmm/application/episodes.h"
#include "boptgmm/domain/random.h"
#include "boptgmm/infrastructure/thread_pool_executor.h"
#include "application/fake_environment.h"
#include "contracts/environment_contract.h"

namespace boptgmm {
namespace {

std::unique_ptr<EnvironmentFactory> FactoryFor(const std::string& task) {
  MujocoEnvironmentConfig config;
  config.task = DefaultTaskParameters(task);
  return MakeMujocoEnvironmentFactory(config);
}

// Visits object-frame waypoints in order at 0.08 m/s, then holds a velocity.
class WaypointController final : public EpisodeController {
 public:
  WaypointController(std::vector<Eigen::Vector3d> waypoints, Eigen::Vector3d final_velocity)
      : waypoints_(std::move(waypoints)), final_velocity_(final_velocity) {}

 private:
  void DoBegin(std::uint64_t, const Observation&) override { next_ = 0; }
  Eigen::Vector3d DoCommand(const Observation& o) noexcept override {
    while (next_ < waypoints_.size() && (waypoints_[next_] - o.p_object_ee).norm() < 0.005) ++next_;
    if (next_ == waypoints_.size()) return final_velocity_;
    const Eigen::Vector3d e = waypoints_[next_] - o.p_object_ee;
    return e * (std::min(0.08, 3.0 * e.norm()) / e.norm());
  }
  std::vector<Eigen::Vector3d> waypoints_;
  Eigen::Vector3d final_velocity_;
  std::size_t next_ = 0;
};

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::filesystem::path WriteTemp(const std::string& name, const std::string& text) {
  const std::filesystem::path path = std::filesystem::temp_directory_path() / name;
  std::ofstream(path) << text;
  return path;
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

}  // namespace

// One TEST_CASE per task: the contract's SECTIONs must not sit in a loop.
TEST_CASE("The MuJoCo hatch keeps the Environment contract", "[adapters][mujoco][contract]") {
  testing::CheckEnvironmentContract(*FactoryFor("hatch"));
}

TEST_CASE("The MuJoCo drawer keeps the Environment contract", "[adapters][mujoco][contract]") {
  testing::CheckEnvironmentContract(*FactoryFor("drawer"));
}

TEST_CASE("The MuJoCo door keeps the Environment contract", "[adapters][mujoco][contract]") {
  testing::CheckEnvironmentContract(*FactoryFor("door"));
}

TEST_CASE("The contract covers every MuJoCo task", "[adapters][mujoco][contract]") {
  CHECK(MujocoTaskNames() == std::vector<std::string>{"hatch", "drawer", "door"});
}

TEST_CASE("Each task's demonstrator succeeds on randomised episodes", "[adapters][mujoco]") {
  for (const std::string& task : MujocoTaskNames()) {
    INFO("task " << task);
    auto factory = FactoryFor(task);
    auto environment = factory->Create();
    auto demonstrator = MakeScriptedDemonstrator(DefaultTaskParameters(task));
    int successes = 0;
    for (std::uint64_t seed : EpisodeSeeds(11, 20)) {
      successes += RunEpisode(*environment, *demonstrator, seed).success() ? 1 : 0;
    }
    CHECK(successes >= 19);
  }
}

TEST_CASE("The door operator approaches the lever slowly", "[adapters][mujoco]") {
  const MujocoTaskParameters door = DefaultTaskParameters("door");
  CHECK(DefaultDemonstratorOptions("door").approach_gain == 1.0);
  CHECK(DefaultDemonstratorOptions("hatch").approach_gain == 2.5);
  // A faster approach (the other tasks' gain) reaches the lever sooner.
  ScriptedDemonstratorOptions fast = DefaultDemonstratorOptions("door");
  fast.approach_gain = 2.5;
  auto environment = FactoryFor("door")->Create();
  auto careful = MakeScriptedDemonstrator(door);
  auto hasty = MakeScriptedDemonstrator(door, fast);
  const auto first_press = [&](EpisodeController& demonstrator) {
    const EpisodeOutcome o = RunEpisode(*environment, demonstrator, 3, {.record_trajectory = true});
    for (std::size_t i = 0; i < o.trajectory.size(); ++i) {
      if (o.trajectory[i].observation.auxiliary_joint > 0.05) return static_cast<int>(i);
    }
    return -1;
  };
  const int careful_step = first_press(*careful);
  const int hasty_step = first_press(*hasty);
  REQUIRE(hasty_step > 0);
  CHECK(careful_step > hasty_step + 5);
  fast.approach_gain = 0.0;
  CHECK_THROWS_WITH(MakeScriptedDemonstrator(door, fast), Catch::Contains("approach gain"));
}

TEST_CASE("Standing still ends at the horizon; flying away leaves the workspace", "[adapters][mujoco]") {
  for (const std::string& task : MujocoTaskNames()) {
    INFO("task " << task);
    auto factory = FactoryFor(task);
    auto environment = factory->Create();
    testing::ConstantController still(Eigen::Vector3d::Zero());
    const EpisodeOutcome idle = RunEpisode(*environment, still, 5);
    CHECK(idle.reason == EpisodeStatus::kHorizon);
    CHECK(idle.steps == 600);
    CHECK(std::abs(idle.final_progress) < 1e-3);

    testing::ConstantController away(Eigen::Vector3d(0.0, 0.0, 1.0));  // clipped to 0.25 m/s
    const EpisodeOutcome fled = RunEpisode(*environment, away, 5);
    CHECK(fled.reason == EpisodeStatus::kLeftWorkspace);
    // At most 0.25 m/s, the box top is >= 0.15 m above the start: >= 18 steps.
    CHECK(fled.steps >= 18);
    CHECK(fled.steps < 100);
  }
}

TEST_CASE("Success fires at the threshold and not before", "[adapters][mujoco]") {
  for (const std::string& task : MujocoTaskNames()) {
    INFO("task " << task);
    const MujocoTaskParameters parameters = DefaultTaskParameters(task);
    auto factory = FactoryFor(task);
    auto environment = factory->Create();
    auto demonstrator = MakeScriptedDemonstrator(parameters);
    const EpisodeOutcome outcome =
        RunEpisode(*environment, *demonstrator, 21, {.record_trajectory = true});
    REQUIRE(outcome.success());
    REQUIRE(outcome.trajectory.size() == static_cast<std::size_t>(outcome.steps) + 1);
    CHECK(outcome.final_progress >= parameters.success_threshold);
    for (std::size_t i = 0; i + 1 < outcome.trajectory.size(); ++i) {
      CHECK(outcome.trajectory[i].observation.object_joint < parameters.success_threshold);
    }
    // A raised threshold is not met by the same episode's last step.
    MujocoTaskParameters raised = parameters;
    raised.success_threshold = outcome.final_progress + 0.01;
    MujocoEnvironmentConfig config;
    config.task = raised;
    auto raised_env = MakeMujocoEnvironmentFactory(config)->Create();
    const EpisodeOutcome longer = RunEpisode(*raised_env, *demonstrator, 21);
    CHECK(longer.steps > outcome.steps);
  }
}

TEST_CASE("With end_on_success off the episode runs on past the threshold", "[adapters][mujoco]") {
  for (const std::string& task : MujocoTaskNames()) {
    INFO("task " << task);
    const MujocoTaskParameters parameters = DefaultTaskParameters(task);
    auto demonstrator = MakeScriptedDemonstrator(parameters);
    const EpisodeOutcome ended =
        RunEpisode(*FactoryFor(task)->Create(), *demonstrator, 21, {.record_trajectory = true});
    REQUIRE(ended.reason == EpisodeStatus::kSuccess);

    MujocoEnvironmentConfig config;
    config.task = parameters;
    config.end_on_success = false;
    auto environment = MakeMujocoEnvironmentFactory(config)->Create();
    const EpisodeOutcome on = RunEpisode(*environment, *demonstrator, 21, {.record_trajectory = true});
    CHECK(on.reason != EpisodeStatus::kSuccess);
    CHECK((on.reason == EpisodeStatus::kHorizon || on.reason == EpisodeStatus::kLeftWorkspace));
    if (on.reason == EpisodeStatus::kHorizon) CHECK(on.steps == 600);
    REQUIRE(on.steps > ended.steps);
    // The same episode up to the step that ended the first one, bit for bit;
    // the joint is at the threshold there and keeps moving afterwards.
    for (int i = 0; i <= ended.steps; ++i) {
      const Observation& a = ended.trajectory[static_cast<std::size_t>(i)].observation;
      const Observation& b = on.trajectory[static_cast<std::size_t>(i)].observation;
      REQUIRE(a.object_joint == b.object_joint);
      REQUIRE(a.p_world_ee == b.p_world_ee);
    }
    CHECK(on.trajectory[static_cast<std::size_t>(ended.steps)].observation.object_joint >=
          parameters.success_threshold);
    CHECK(on.steps >= ended.steps + 30);
  }
}

TEST_CASE("Randomisation covers the task's ranges", "[adapters][mujoco]") {
  for (const std::string& task : MujocoTaskNames()) {
    INFO("task " << task);
    const MujocoTaskParameters p = DefaultTaskParameters(task);
    auto environment = FactoryFor(task)->Create();
    Eigen::Vector3d object_min = Eigen::Vector3d::Constant(1e9), object_max = -object_min;
    Eigen::Vector3d start_min = object_min, start_max = object_max;
    for (std::uint64_t seed : EpisodeSeeds(3, 300)) {
      const Observation o = environment->Reset(seed);
      // Yaw is 0 by default, so the object position is p_world − p_object.
      const Eigen::Vector3d object = o.p_world_ee - o.p_object_ee;
      object_min = object_min.cwiseMin(object);
      object_max = object_max.cwiseMax(object);
      start_min = start_min.cwiseMin(o.p_world_ee);
      start_max = start_max.cwiseMax(o.p_world_ee);
      CHECK(o.object_joint == 0.0);
    }
    const double tolerance = 1e-9;
    const auto covers = [&](double lo, double hi, const UniformRange& r) {
      const double width = r.high - r.low;
      return lo >= r.low - tolerance && hi <= r.high + tolerance && lo <= r.low + 0.05 * width &&
             hi >= r.high - 0.05 * width;
    };
    CHECK(covers(object_min.x(), object_max.x(), p.object_x));
    CHECK(covers(object_min.y(), object_max.y(), p.object_y));
    CHECK(object_min.z() == Approx(p.object_z));
    CHECK(covers(start_min.x(), start_max.x(), p.start_x));
    CHECK(covers(start_min.y(), start_max.y(), p.start_y));
    CHECK(covers(start_min.z(), start_max.z(), p.start_z));
    // Same seed, same scene.
    const Observation a = environment->Reset(99);
    const Observation b = environment->Reset(99);
    CHECK(a.p_world_ee == b.p_world_ee);
    CHECK(a.p_object_ee == b.p_object_ee);
  }
}

TEST_CASE("Yaw randomisation rotates commands into the object frame", "[adapters][mujoco]") {
  MujocoEnvironmentConfig config;
  config.task = DefaultTaskParameters("hatch");
  config.task.object_yaw = {0.5, 0.5};
  auto environment = MakeMujocoEnvironmentFactory(config)->Create();
  const Observation start = environment->Reset(4);
  StepResult result{start, EpisodeStatus::kRunning};
  for (int i = 0; i < 30; ++i) result = environment->Step(Eigen::Vector3d(0.0, 0.05, 0.0));
  const Eigen::Vector3d moved_object = result.observation.p_object_ee - start.p_object_ee;
  const Eigen::Vector3d moved_world = result.observation.p_world_ee - start.p_world_ee;
  CHECK(moved_object.y() == Approx(0.05).margin(0.006));  // 1 s at 0.05 m/s, minus lag
  CHECK(std::abs(moved_object.x()) < 1e-3);
  CHECK(moved_world.x() == Approx(-std::sin(0.5) * moved_object.y()).margin(1e-3));
  CHECK(moved_world.y() == Approx(std::cos(0.5) * moved_object.y()).margin(1e-3));
}

TEST_CASE("The door stays latched until the handle is pressed", "[adapters][mujoco]") {
  const MujocoTaskParameters p = DefaultTaskParameters("door");
  auto environment = FactoryFor("door")->Create();
  // Into the gap between lever and door without pressing, then pull.
  WaypointController pull_only({Eigen::Vector3d(-0.012, 0.075, 0.06),
                                Eigen::Vector3d(-0.012, 0.075, -0.02)},
                               Eigen::Vector3d(-0.1, 0.0, 0.0));
  const EpisodeOutcome outcome = RunEpisode(*environment, pull_only, 8, {.record_trajectory = true});
  double max_hinge = 0.0, max_force = 0.0;
  for (const EpisodeStep& step : outcome.trajectory) {
    max_hinge = std::max(max_hinge, step.observation.object_joint);
    max_force = std::max(max_force, step.observation.f_world_wrist.norm());
    CHECK(step.observation.auxiliary_joint < p.latch_release);
  }
  CHECK_FALSE(outcome.success());
  CHECK(max_hinge < p.latch_hold_angle);
  CHECK(max_force > 5.0);  // it really pulled on the lever
}

TEST_CASE("A NaN command ends the episode as a simulation error", "[adapters][mujoco]") {
  auto environment = FactoryFor("hatch")->Create();
  environment->Reset(1);
  const StepResult ok = environment->Step(Eigen::Vector3d(0.01, 0, 0));
  REQUIRE(ok.status == EpisodeStatus::kRunning);
  const StepResult bad =
      environment->Step(Eigen::Vector3d(std::numeric_limits<double>::quiet_NaN(), 0, 0));
  CHECK(bad.status == EpisodeStatus::kSimulationError);
  CHECK(environment->FailureMessage().find("non-finite") != std::string::npos);
  // Further steps change nothing; a reset starts afresh.
  CHECK(environment->Step(Eigen::Vector3d::Zero()).status == EpisodeStatus::kSimulationError);
  environment->Reset(1);
  CHECK(environment->Step(Eigen::Vector3d::Zero()).status == EpisodeStatus::kRunning);
  CHECK(environment->FailureMessage().empty());
}

TEST_CASE("A diverging simulation ends the episode as a simulation error", "[adapters][mujoco]") {
  const std::filesystem::path shipped =
      std::filesystem::path(MujocoModelDirectory()) / "hatch.xml";
  // An absurdly stiff actuator with no damping blows up within a few steps.
  std::string text = ReadFile(shipped);
  for (const char* axis : {"ee_x", "ee_y", "ee_z"}) {
    text = Replace(text, std::string("<position name=\"") + axis + "\" joint=\"" + axis +
                             "\" kp=\"1500\"/>",
                   std::string("<position name=\"") + axis + "\" joint=\"" + axis +
                       "\" kp=\"1e12\"/>");
  }
  MujocoEnvironmentConfig config;
  config.task = DefaultTaskParameters("hatch");
  config.model_path = WriteTemp("boptgmm_test_diverging_hatch.xml", text).string();
  auto environment = MakeMujocoEnvironmentFactory(config)->Create();
  testing::ConstantController mover(Eigen::Vector3d(0.1, 0.0, 0.0));
  const EpisodeOutcome outcome = RunEpisode(*environment, mover, 1);
  CHECK(outcome.reason == EpisodeStatus::kSimulationError);
  CHECK(outcome.message.find("diverged") != std::string::npos);
  CHECK(outcome.steps < 600);
}

TEST_CASE("Missing or malformed MJCF gives a clear error", "[adapters][mujoco]") {
  MujocoEnvironmentConfig config;
  config.task = DefaultTaskParameters("drawer");

  config.model_path = "/nonexistent/drawer.xml";
  CHECK_THROWS_WITH(MakeMujocoEnvironmentFactory(config),
                    Catch::Contains("/nonexistent/drawer.xml") && Catch::Contains("does not exist"));

  config.model_path = WriteTemp("boptgmm_test_malformed.xml", "<mujoco><worldbody><body>").string();
  CHECK_THROWS_AS(MakeMujocoEnvironmentFactory(config), SimulationModelError);
  CHECK_THROWS_WITH(MakeMujocoEnvironmentFactory(config),
                    Catch::Contains("cannot load MuJoCo model") &&
                        Catch::Contains("boptgmm_test_malformed.xml"));

  const std::string shipped =
      ReadFile(std::filesystem::path(MujocoModelDirectory()) / "drawer.xml");
  config.model_path =
      WriteTemp("boptgmm_test_no_joint.xml",
                Replace(shipped, "name=\"object_joint\"", "name=\"renamed_joint\""))
          .string();
  CHECK_THROWS_WITH(MakeMujocoEnvironmentFactory(config), Catch::Contains("'object_joint'"));

  config.model_path =
      WriteTemp("boptgmm_test_bad_timestep.xml",
                Replace(shipped, "timestep=\"0.004166666666666667\"", "timestep=\"0.003\""))
          .string();
  CHECK_THROWS_WITH(MakeMujocoEnvironmentFactory(config), Catch::Contains("does not divide"));

  config.model_path.clear();
  config.task.object_x = {0.6, 0.5};
  CHECK_THROWS_WITH(MakeMujocoEnvironmentFactory(config), Catch::Contains("object_x"));
  CHECK_THROWS_WITH(DefaultTaskParameters("window"), Catch::Contains("hatch, drawer, door"));
}

TEST_CASE("The substep count comes from the model's timestep", "[adapters][mujoco]") {
  MujocoEnvironmentConfig config;
  config.task = DefaultTaskParameters("hatch");
  CHECK(MakeMujocoEnvironmentFactory(config)->info().simulation_substeps == 8);
  const std::string shipped = ReadFile(std::filesystem::path(MujocoModelDirectory()) / "hatch.xml");
  config.model_path = WriteTemp("boptgmm_test_fine_timestep.xml",
                                Replace(shipped, "timestep=\"0.004166666666666667\"",
                                        "timestep=\"0.0020833333333333333\""))
                          .string();
  const auto fine = MakeMujocoEnvironmentFactory(config);
  CHECK(fine->info().simulation_substeps == 16);
  // The finer step moves the finger the same way (to within 1 mm in 1 s).
  config.model_path.clear();
  auto coarse_env = MakeMujocoEnvironmentFactory(config)->Create();
  auto fine_env = fine->Create();
  coarse_env->Reset(4);
  fine_env->Reset(4);
  StepResult coarse{}, fine_result{};
  for (int i = 0; i < 30; ++i) {
    coarse = coarse_env->Step(Eigen::Vector3d(0.05, 0.02, -0.03));
    fine_result = fine_env->Step(Eigen::Vector3d(0.05, 0.02, -0.03));
  }
  CHECK((coarse.observation.p_world_ee - fine_result.observation.p_world_ee).norm() < 1e-3);
}

TEST_CASE("Episode outcomes do not depend on the number of threads", "[adapters][mujoco]") {
  for (const std::string& task : {std::string("hatch"), std::string("door")}) {
    INFO("task " << task);
    auto factory = FactoryFor(task);
    const MujocoTaskParameters parameters = DefaultTaskParameters(task);
    const ControllerFactory demonstrators = [&] { return MakeScriptedDemonstrator(parameters); };
    const std::vector<std::uint64_t> seeds = EpisodeSeeds(17, 6);
    SerialExecutor serial;
    ThreadPoolExecutor pool(2);
    const auto one = RunEpisodes(*factory, demonstrators, seeds, serial, {.record_trajectory = true});
    const auto two = RunEpisodes(*factory, demonstrators, seeds, pool, {.record_trajectory = true});
    REQUIRE(one.size() == two.size());
    for (std::size_t i = 0; i < one.size(); ++i) {
      CHECK(one[i].reason == two[i].reason);
      CHECK(one[i].steps == two[i].steps);
      CHECK(one[i].final_progress == two[i].final_progress);
      REQUIRE(one[i].trajectory.size() == two[i].trajectory.size());
      const Observation& a = one[i].trajectory.back().observation;
      const Observation& b = two[i].trajectory.back().observation;
      CHECK(a.p_world_ee == b.p_world_ee);
      CHECK(a.f_world_wrist == b.f_world_wrist);
    }
  }
}

TEST_CASE("The wrist sensor feels contact", "[adapters][mujoco]") {
  // Pushing the hatch: the finger presses on the handle along +x.
  auto environment = FactoryFor("hatch")->Create();
  auto demonstrator = MakeScriptedDemonstrator(DefaultTaskParameters("hatch"));
  const EpisodeOutcome outcome = RunEpisode(*environment, *demonstrator, 2, {.record_trajectory = true});
  REQUIRE(outcome.success());
  const Observation& first = outcome.trajectory.front().observation;
  CHECK(first.f_world_wrist.norm() < 1e-6);  // free space, no gravity
  double max_push = 0.0;
  for (const EpisodeStep& step : outcome.trajectory) {
    if (step.observation.object_joint > 0.02) {
      max_push = std::max(max_push, std::abs(step.observation.f_world_wrist.x()));
    }
  }
  CHECK(max_push > 2.0);  // more than the panel's 3 N friction shared over time
}

}  // namespace boptgmm
