#include <cmath>
#include <sstream>

#include "boptgmm/adapters/mujoco/mujoco_tasks.h"

namespace boptgmm {
namespace {

bool RangeIsValid(const UniformRange& range, const char* name, std::string* error) {
  if (std::isfinite(range.low) && std::isfinite(range.high) && range.low <= range.high) return true;
  if (error != nullptr) {
    std::ostringstream out;
    out << name << " = [" << range.low << ", " << range.high << "] is not a finite ordered range";
    *error = out.str();
  }
  return false;
}

bool Fail(std::string* error, const std::string& message) {
  if (error != nullptr) *error = message;
  return false;
}

}  // namespace

bool MujocoTaskParameters::IsValid(std::string* error) const {
  if (name.empty()) return Fail(error, "task name is empty");
  if (model_file.empty()) return Fail(error, "model_file is empty");
  if (!(success_threshold > 0.0) || !std::isfinite(success_threshold)) {
    return Fail(error, "success_threshold = " + std::to_string(success_threshold) +
                           " must be positive and finite");
  }
  for (const auto& [range, range_name] :
       {std::pair{&object_x, "object_x"}, std::pair{&object_y, "object_y"},
        std::pair{&object_yaw, "object_yaw"}, std::pair{&start_x, "start_x"},
        std::pair{&start_y, "start_y"}, std::pair{&start_z, "start_z"}}) {
    if (!RangeIsValid(*range, range_name, error)) return false;
  }
  if (!std::isfinite(object_z)) return Fail(error, "object_z is not finite");
  if (!workspace_low.allFinite() || !workspace_high.allFinite() ||
      !(workspace_low.array() < workspace_high.array()).all()) {
    std::ostringstream out;
    out << "workspace [" << workspace_low.transpose() << "] .. [" << workspace_high.transpose()
        << "] is empty or not finite";
    return Fail(error, out.str());
  }
  if (has_latch && !(latch_release > 0.0 && latch_hold_angle > 0.0 && latch_stiffness > 0.0 &&
                     latch_damping >= 0.0)) {
    return Fail(error, "latch parameters must be positive (damping >= 0)");
  }
  return true;
}

bool MujocoControllerParameters::IsValid(std::string* error) const {
  if (horizon < 1) return Fail(error, "horizon = " + std::to_string(horizon) + " < 1");
  if (!(control_rate_hz > 0.0) || !std::isfinite(control_rate_hz)) {
    return Fail(error, "control_rate_hz = " + std::to_string(control_rate_hz) + " must be > 0");
  }
  if (!(max_speed > 0.0) || !std::isfinite(max_speed)) {
    return Fail(error, "max_speed = " + std::to_string(max_speed) + " must be > 0");
  }
  if (!(max_lead > 0.0) || !std::isfinite(max_lead)) {
    return Fail(error, "max_lead = " + std::to_string(max_lead) + " must be > 0");
  }
  return true;
}

std::vector<std::string> MujocoTaskNames() { return {"hatch", "drawer", "door"}; }

MujocoTaskParameters DefaultTaskParameters(std::string_view task_name) {
  const bool hatch = task_name == "hatch";
  const bool drawer = task_name == "drawer";
  const bool door = task_name == "door";
  if (!hatch && !drawer && !door) {
    std::string known;
    for (const std::string& name : MujocoTaskNames()) known += (known.empty() ? "" : ", ") + name;
    throw InvalidArgument("unknown task '" + std::string(task_name) + "' (known: " + known + ")");
  }
  // Ranges of the paper's public reference implementation (the environments of
  // github.com/robot-learning-freiburg/rl_tasks used by
  // robot-learning-freiburg/bopt_gmm); the lateral and vertical ranges are
  // the same for every task.
  MujocoTaskParameters p;
  p.name = std::string(task_name);
  p.model_file = p.name + ".xml";
  p.object_y = {-0.10, 0.10};
  p.object_z = 0.20;
  p.start_y = {-0.05, 0.05};
  p.start_z = {0.30, 0.35};
  if (hatch) {
    p.success_threshold = 0.15;
    p.object_x = {0.30, 0.35};
    p.start_x = {0.35, 0.45};
    p.workspace_low = Eigen::Vector3d(-0.20, -0.30, -0.05);
    p.workspace_high = Eigen::Vector3d(0.45, 0.30, 0.30);
    return p;
  }
  // The drawer and the door stand in the same place; the door swings wider.
  p.object_x = {0.50, 0.55};
  p.start_x = {0.30, 0.40};
  p.workspace_low = Eigen::Vector3d(-0.45, -0.30, -0.12);
  p.workspace_high = Eigen::Vector3d(0.20, door ? 0.40 : 0.30, 0.30);
  if (drawer) {
    p.success_threshold = 0.18;
    return p;
  }
  p.success_threshold = 35.0 * M_PI / 180.0;
  p.progress_unit = "rad";
  p.has_latch = true;
  p.latch_release = 0.3;  // half of the handle's 0.6 rad range
  p.latch_hold_angle = 0.05;
  p.latch_stiffness = 1000.0;
  p.latch_damping = 10.0;
  return p;
}

}  // namespace boptgmm
