#pragma once
// Private: the loaded model with the indices the adapter needs, and the
// per-episode scene randomisation, shared by the environment and the scene
// camera so that both place the object of an episode seed identically.

#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include <Eigen/Core>
#include <mujoco/mujoco.h>

#include "boptgmm/adapters/mujoco/mujoco_tasks.h"

namespace boptgmm::mujoco_internal {

// The immutable model and the indices the environment needs, shared by every
// environment of one factory (MuJoCo allows one mjModel across threads).
struct LoadedModel {
  mjModel* model = nullptr;
  std::string path;
  int object_mocap = -1;
  std::array<int, 3> ee_qpos{};
  std::array<int, 3> ee_actuator{};
  int object_qpos = -1;
  int object_dof = -1;
  int handle_qpos = -1;  // -1 when the model has no handle_joint
  int force_adr = -1;
  int torque_adr = -1;
  int substeps = 0;

  LoadedModel() = default;
  LoadedModel(const LoadedModel&) = delete;
  LoadedModel& operator=(const LoadedModel&) = delete;
  ~LoadedModel() {
    if (model != nullptr) mj_deleteModel(model);
  }
};

// Loads and checks `path` (loads are serialised: mj_loadXML swaps MuJoCo's
// global error handler). @throws SimulationModelError as
// MakeMujocoEnvironmentFactory documents.
std::shared_ptr<const LoadedModel> LoadModel(const std::string& path,
                                             const MujocoTaskParameters& task,
                                             const MujocoControllerParameters& controller);

// The model file of a config: model_path, or the task's shipped model.
std::string ModelPathOf(const MujocoEnvironmentConfig& config);

// What an episode seed randomises: the object frame's pose in the world and
// the end effector's start (world, m).
struct EpisodeScene {
  Eigen::Vector3d p_world_object = Eigen::Vector3d::Zero();
  double yaw = 0.0;  // about world z (rad)
  Eigen::Vector3d p_world_ee_start = Eigen::Vector3d::Zero();
};

// The scene of `episode_seed` (the draw order is part of the task
// definition: changing it changes every episode of a seed).
EpisodeScene DrawEpisodeScene(const MujocoTaskParameters& task, std::uint64_t episode_seed);

// Moves the `object` mocap body of `data` to the scene's pose.
void PlaceObject(const LoadedModel& loaded, const EpisodeScene& scene, mjData* data);

}  // namespace boptgmm::mujoco_internal
