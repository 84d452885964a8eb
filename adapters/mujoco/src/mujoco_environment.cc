#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <utility>

#include <Eigen/Geometry>
#include <mujoco/mujoco.h>

#include "boptgmm/adapters/mujoco/mujoco_tasks.h"
#include "boptgmm/domain/random.h"
#include "mujoco_guard.h"
#include "mujoco_model.h"

#ifndef BOPTGMM_MUJOCO_MODEL_DIR
#error "BOPTGMM_MUJOCO_MODEL_DIR must name the directory of the shipped MJCF models"
#endif

namespace boptgmm {

std::string MujocoModelDirectory() { return BOPTGMM_MUJOCO_MODEL_DIR; }

namespace {

using mujoco_internal::GuardedForward;
using mujoco_internal::GuardedMakeData;
using mujoco_internal::GuardedReset;
using mujoco_internal::GuardedStep;
using mujoco_internal::LoadedModel;

double Draw(RandomEngine& rng, const UniformRange& range) {
  return range.low + (range.high - range.low) * UniformUnit(rng);
}

int RequireId(const LoadedModel& loaded, int type, const char* name, const char* what) {
  const int id = mj_name2id(loaded.model, type, name);
  if (id < 0) {
    throw SimulationModelError("MuJoCo model '" + loaded.path + "' has no " + what + " named '" +
                               name + "'");
  }
  return id;
}

}  // namespace

namespace mujoco_internal {

std::shared_ptr<const LoadedModel> LoadModel(const std::string& path,
                                             const MujocoTaskParameters& task,
                                             const MujocoControllerParameters& controller) {
  mujoco_internal::InstallHandlers();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw SimulationModelError("MuJoCo model file '" + path + "' does not exist or is not a file");
  }
  auto loaded = std::make_shared<LoadedModel>();
  loaded->path = path;
  {
    // mj_loadXML swaps MuJoCo's global error handler while it compiles, so
    // loads must not overlap.
    static std::mutex load_mutex;
    std::lock_guard<std::mutex> lock(load_mutex);
    std::array<char, 1024> error{};
    loaded->model = mj_loadXML(path.c_str(), nullptr, error.data(), static_cast<int>(error.size()));
    if (loaded->model == nullptr) {
      throw SimulationModelError("cannot load MuJoCo model '" + path + "': " + error.data());
    }
  }
  const mjModel* m = loaded->model;

  const int object_body = RequireId(*loaded, mjOBJ_BODY, "object", "body");
  loaded->object_mocap = m->body_mocapid[object_body];
  if (loaded->object_mocap < 0) {
    throw SimulationModelError("MuJoCo model '" + path +
                               "': body 'object' must be a mocap body (mocap=\"true\")");
  }
  const char* const axes[3] = {"ee_x", "ee_y", "ee_z"};
  for (int i = 0; i < 3; ++i) {
    const int joint = RequireId(*loaded, mjOBJ_JOINT, axes[i], "joint");
    if (m->jnt_type[joint] != mjJNT_SLIDE) {
      throw SimulationModelError("MuJoCo model '" + path + "': joint '" + axes[i] +
                                 "' must be a slide joint");
    }
    loaded->ee_qpos[static_cast<std::size_t>(i)] = m->jnt_qposadr[joint];
    loaded->ee_actuator[static_cast<std::size_t>(i)] =
        RequireId(*loaded, mjOBJ_ACTUATOR, axes[i], "actuator");
  }
  const int object_joint = RequireId(*loaded, mjOBJ_JOINT, "object_joint", "joint");
  if (m->jnt_type[object_joint] != mjJNT_SLIDE && m->jnt_type[object_joint] != mjJNT_HINGE) {
    throw SimulationModelError("MuJoCo model '" + path +
                               "': joint 'object_joint' must be a slide or hinge joint");
  }
  loaded->object_qpos = m->jnt_qposadr[object_joint];
  loaded->object_dof = m->jnt_dofadr[object_joint];
  const int handle_joint = mj_name2id(m, mjOBJ_JOINT, "handle_joint");
  if (handle_joint >= 0) {
    loaded->handle_qpos = m->jnt_qposadr[handle_joint];
  } else if (task.has_latch) {
    RequireId(*loaded, mjOBJ_JOINT, "handle_joint", "joint (the latched task needs one)");
  }
  const int force = RequireId(*loaded, mjOBJ_SENSOR, "wrist_force", "sensor");
  const int torque = RequireId(*loaded, mjOBJ_SENSOR, "wrist_torque", "sensor");
  loaded->force_adr = m->sensor_adr[force];
  loaded->torque_adr = m->sensor_adr[torque];

  const double period = 1.0 / controller.control_rate_hz;
  const double ratio = period / m->opt.timestep;
  loaded->substeps = static_cast<int>(std::lround(ratio));
  if (loaded->substeps < 1 || std::abs(ratio - loaded->substeps) > 1e-6 * ratio) {
    char message[256];
    std::snprintf(message, sizeof message,
                  "': timestep %.9g s does not divide the control period %.9g s", m->opt.timestep,
                  period);
    throw SimulationModelError("MuJoCo model '" + path + message);
  }
  return loaded;
}

std::string ModelPathOf(const MujocoEnvironmentConfig& config) {
  if (!config.model_path.empty()) return config.model_path;
  return (std::filesystem::path(MujocoModelDirectory()) / config.task.model_file).string();
}

EpisodeScene DrawEpisodeScene(const MujocoTaskParameters& task, std::uint64_t episode_seed) {
  RandomEngine rng(episode_seed);
  EpisodeScene scene;
  scene.p_world_object =
      Eigen::Vector3d(Draw(rng, task.object_x), Draw(rng, task.object_y), task.object_z);
  scene.yaw = Draw(rng, task.object_yaw);
  scene.p_world_ee_start =
      Eigen::Vector3d(Draw(rng, task.start_x), Draw(rng, task.start_y), Draw(rng, task.start_z));
  return scene;
}

void PlaceObject(const LoadedModel& loaded, const EpisodeScene& scene, mjData* data) {
  const int mocap = loaded.object_mocap;
  for (int i = 0; i < 3; ++i) data->mocap_pos[3 * mocap + i] = scene.p_world_object(i);
  data->mocap_quat[4 * mocap + 0] = std::cos(0.5 * scene.yaw);
  data->mocap_quat[4 * mocap + 1] = 0.0;
  data->mocap_quat[4 * mocap + 2] = 0.0;
  data->mocap_quat[4 * mocap + 3] = std::sin(0.5 * scene.yaw);
}

}  // namespace mujoco_internal

namespace {

using mujoco_internal::DrawEpisodeScene;
using mujoco_internal::LoadModel;

class MujocoEnvironment final : public Environment {
 public:
  MujocoEnvironment(std::shared_ptr<const LoadedModel> loaded, const MujocoTaskParameters& task,
                    const MujocoControllerParameters& controller, bool end_on_success,
                    const EnvironmentInfo& info)
      : loaded_(std::move(loaded)),
        task_(task),
        controller_(controller),
        end_on_success_(end_on_success),
        info_(info) {
    data_ = GuardedMakeData(loaded_->model);
    if (data_ == nullptr) {
      throw SimulationModelError("cannot allocate MuJoCo data for '" + loaded_->path +
                                 "': " + mujoco_internal::LastErrorMessage());
    }
    period_ = info_.control_period.count();
  }
  ~MujocoEnvironment() override { mj_deleteData(data_); }

 private:
  Observation DoReset(std::uint64_t episode_seed) override {
    const mjModel* m = loaded_->model;
    failure_[0] = '\0';
    if (!GuardedReset(m, data_)) {
      throw SimulationModelError(std::string("MuJoCo reset failed: ") +
                                 mujoco_internal::LastErrorMessage());
    }
    const mujoco_internal::EpisodeScene scene = DrawEpisodeScene(task_, episode_seed);
    p_world_object_ = scene.p_world_object;
    const Eigen::Vector3d start = scene.p_world_ee_start;
    R_world_object_ = Eigen::AngleAxisd(scene.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    mujoco_internal::PlaceObject(*loaded_, scene, data_);
    for (int i = 0; i < 3; ++i) {
      data_->qpos[loaded_->ee_qpos[static_cast<std::size_t>(i)]] = start(i);
      data_->ctrl[loaded_->ee_actuator[static_cast<std::size_t>(i)]] = start(i);
    }
    target_world_ = start;
    steps_ = 0;
    status_ = EpisodeStatus::kRunning;
    if (!GuardedForward(m, data_)) {
      throw SimulationModelError(std::string("MuJoCo forward failed at reset: ") +
                                 mujoco_internal::LastErrorMessage());
    }
    last_ = Observe();
    return last_;
  }

  // The port calls this only while the episode runs and with a finite
  // command (Environment::Step refuses a non-finite one itself).
  StepResult DoStep(const Eigen::Vector3d& v_object_ee) noexcept override {
    // Object-frame command → world frame, speed-limited, integrated into a
    // target that may lead the end effector by at most max_lead.
    Eigen::Vector3d v_world = R_world_object_ * v_object_ee;
    const double speed = v_world.norm();
    if (speed > controller_.max_speed) v_world *= controller_.max_speed / speed;
    const Eigen::Vector3d p_ee = last_.p_world_ee;
    Eigen::Vector3d lead = target_world_ + v_world * period_ - p_ee;
    const double lead_norm = lead.norm();
    if (lead_norm > controller_.max_lead) lead *= controller_.max_lead / lead_norm;
    target_world_ = p_ee + lead;

    const mjModel* m = loaded_->model;
    for (int i = 0; i < 3; ++i) {
      data_->ctrl[loaded_->ee_actuator[static_cast<std::size_t>(i)]] = target_world_(i);
    }
    for (int substep = 0; substep < loaded_->substeps; ++substep) {
      ApplyLatch();
      if (!GuardedStep(m, data_)) {
        char message[600];
        std::snprintf(message, sizeof message, "MuJoCo error: %s",
                      mujoco_internal::LastErrorMessage());
        return Fail(message);
      }
      if (const char* problem = Divergence()) return Fail(problem);
    }
    ++steps_;
    last_ = Observe();
    if (end_on_success_ && last_.object_joint >= task_.success_threshold) {
      status_ = EpisodeStatus::kSuccess;
    } else if (!InWorkspace(last_.p_object_ee)) {
      status_ = EpisodeStatus::kLeftWorkspace;
    } else if (steps_ >= controller_.horizon) {
      status_ = EpisodeStatus::kHorizon;
    }
    return {last_, status_};
  }

  std::string DoFailureMessage() const override { return failure_; }
  const EnvironmentInfo& DoInfo() const override { return info_; }

  // The latch is a stiff spring-damper on the hinge, applied per substep
  // through qfrc_applied (per-data state: the shared model stays immutable).
  void ApplyLatch() noexcept {
    if (!task_.has_latch) return;
    const double hinge = data_->qpos[loaded_->object_qpos];
    const double handle = data_->qpos[loaded_->handle_qpos];
    double torque = 0.0;
    if (handle < task_.latch_release && hinge < task_.latch_hold_angle) {
      torque = -task_.latch_stiffness * hinge - task_.latch_damping * data_->qvel[loaded_->object_dof];
    }
    data_->qfrc_applied[loaded_->object_dof] = torque;
  }

  // Non-null when the last substep diverged. MuJoCo resets mjData itself on a
  // bad qpos/qvel/qacc and only counts a warning, so the counters are the
  // reliable signal; the finiteness check catches what slips through.
  const char* Divergence() const noexcept {
    const mjModel* m = loaded_->model;
    if (data_->warning[mjWARN_BADQACC].number > 0) return "simulation diverged (bad qacc)";
    if (data_->warning[mjWARN_BADQVEL].number > 0) return "simulation diverged (bad qvel)";
    if (data_->warning[mjWARN_BADQPOS].number > 0) return "simulation diverged (bad qpos)";
    if (data_->warning[mjWARN_BADCTRL].number > 0) return "bad control value";
    for (int i = 0; i < m->nq; ++i) {
      if (!std::isfinite(data_->qpos[i])) return "simulation diverged (non-finite qpos)";
    }
    for (int i = 0; i < m->nv; ++i) {
      if (!std::isfinite(data_->qvel[i]) || std::abs(data_->qvel[i]) > 1e3) {
        return "simulation diverged (velocity above 1e3)";
      }
    }
    return nullptr;
  }

  StepResult Fail(const char* message) noexcept {
    std::strncpy(failure_, message, sizeof failure_ - 1);
    failure_[sizeof failure_ - 1] = '\0';
    status_ = EpisodeStatus::kSimulationError;
    return {last_, status_};
  }

  bool InWorkspace(const Eigen::Vector3d& p) const noexcept {
    return (p.array() >= task_.workspace_low.array()).all() &&
           (p.array() <= task_.workspace_high.array()).all();
  }

  Observation Observe() const noexcept {
    Observation o;
    for (int i = 0; i < 3; ++i) {
      o.p_world_ee(i) = data_->qpos[loaded_->ee_qpos[static_cast<std::size_t>(i)]];
      o.f_world_wrist(i) = data_->sensordata[loaded_->force_adr + i];
      o.tau_world_wrist(i) = data_->sensordata[loaded_->torque_adr + i];
    }
    o.p_object_ee = R_world_object_.transpose() * (o.p_world_ee - p_world_object_);
    o.object_joint = data_->qpos[loaded_->object_qpos];
    o.object_joint_velocity = data_->qvel[loaded_->object_dof];
    o.auxiliary_joint = loaded_->handle_qpos >= 0 ? data_->qpos[loaded_->handle_qpos] : 0.0;
    o.time = std::chrono::duration<double>(steps_ * period_);
    return o;
  }

  std::shared_ptr<const LoadedModel> loaded_;
  MujocoTaskParameters task_;
  MujocoControllerParameters controller_;
  bool end_on_success_ = true;
  EnvironmentInfo info_;
  mjData* data_ = nullptr;
  double period_ = 1.0 / 30.0;

  Eigen::Vector3d p_world_object_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_world_object_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d target_world_ = Eigen::Vector3d::Zero();
  Observation last_;
  int steps_ = 0;
  EpisodeStatus status_ = EpisodeStatus::kHorizon;
  char failure_[640] = "";
};

class MujocoEnvironmentFactory final : public EnvironmentFactory {
 public:
  explicit MujocoEnvironmentFactory(const MujocoEnvironmentConfig& config)
      : task_(config.task), controller_(config.controller), end_on_success_(config.end_on_success) {
    std::string error;
    if (!task_.IsValid(&error)) throw InvalidArgument("MuJoCo task parameters: " + error);
    if (!controller_.IsValid(&error)) throw InvalidArgument("MuJoCo controller parameters: " + error);
    loaded_ = LoadModel(mujoco_internal::ModelPathOf(config), task_, controller_);
    info_.name = task_.name;
    info_.horizon = controller_.horizon;
    info_.control_period = std::chrono::duration<double>(1.0 / controller_.control_rate_hz);
    info_.success_threshold = task_.success_threshold;
    info_.progress_unit = task_.progress_unit;
    info_.simulation_substeps = loaded_->substeps;
  }

 private:
  std::unique_ptr<Environment> DoCreate() const override {
    return std::make_unique<MujocoEnvironment>(loaded_, task_, controller_, end_on_success_, info_);
  }
  const EnvironmentInfo& DoInfo() const override { return info_; }

  MujocoTaskParameters task_;
  MujocoControllerParameters controller_;
  bool end_on_success_ = true;
  EnvironmentInfo info_;
  std::shared_ptr<const LoadedModel> loaded_;
};

}  // namespace

std::unique_ptr<EnvironmentFactory> MakeMujocoEnvironmentFactory(
    const MujocoEnvironmentConfig& config) {
  return std::make_unique<MujocoEnvironmentFactory>(config);
}

}  // namespace boptgmm
