// Scripted teleoperators for the shipped task models. Waypoints are in the
// object frame and match models/*.xml; the test suite checks that each
// demonstrator still succeeds when a model changes.

#include <algorithm>
#include <cmath>

#include "boptgmm/adapters/mujoco/mujoco_tasks.h"
#include "boptgmm/domain/random.h"

namespace boptgmm {
namespace {

enum class Task { kHatch, kDrawer, kDoor };

// Gain (1/s) of the moves after the first waypoint: the operator slows down
// within a few centimetres of them.
constexpr double kWaypointGain = 2.5;

double Draw(RandomEngine& rng, const UniformRange& range) {
  return range.low + (range.high - range.low) * UniformUnit(rng);
}

class ScriptedDemonstrator final : public EpisodeController {
 public:
  ScriptedDemonstrator(Task task, const ScriptedDemonstratorOptions& options)
      : task_(task), options_(options) {}

 private:
  void DoBegin(std::uint64_t episode_seed, const Observation& initial) override {
    // Its own stream, so the operator's noise is independent of the scene's
    // randomisation drawn from the same episode seed.
    rng_.seed(DeriveSeed(episode_seed, 0x64656d6f));
    speed_ = Draw(rng_, options_.speed);
    smoothing_ = Draw(rng_, options_.smoothing_time);
    for (int i = 0; i < 3; ++i) {
      jitter_(i) = options_.waypoint_jitter * (2.0 * UniformUnit(rng_) - 1.0);
    }
    command_.setZero();
    noise_.setZero();
    phase_ = 0;
    // The operator lines up with the middle of the handle, within reach.
    const double y = initial.p_object_ee.y();
    switch (task_) {
      case Task::kHatch: lateral_ = std::clamp(y, -0.08, 0.08); break;
      case Task::kDrawer: lateral_ = std::clamp(y, -0.03, 0.03); break;
      case Task::kDoor: lateral_ = 0.075; break;
    }
  }

  Eigen::Vector3d DoCommand(const Observation& o) noexcept override {
    const Eigen::Vector3d p = o.p_object_ee;
    Eigen::Vector3d desired = Eigen::Vector3d::Zero();
    switch (task_) {
      case Task::kHatch: desired = Hatch(p); break;
      case Task::kDrawer: desired = Drawer(p); break;
      case Task::kDoor: desired = Door(p, o); break;
    }
    // A human smooths the command (first-order lag) and wobbles around it
    // (Ornstein–Uhlenbeck noise).
    const double dt = options_.control_period;
    command_ += (dt / (smoothing_ + dt)) * (desired - command_);
    const double tau = options_.noise_correlation_time;
    const double kick = options_.velocity_noise * std::sqrt(2.0 * dt / tau);
    for (int i = 0; i < 3; ++i) noise_(i) += -noise_(i) * dt / tau + kick * StandardNormal(rng_);
    return command_ + noise_;
  }

  // Towards `goal` at cruise speed, slowing within speed / gain of it (the
  // speed is then gain × distance).
  Eigen::Vector3d Towards(const Eigen::Vector3d& p, const Eigen::Vector3d& goal,
                          double gain = kWaypointGain) const {
    const Eigen::Vector3d error = goal - p;
    const double distance = error.norm();
    if (distance < 1e-9) return Eigen::Vector3d::Zero();
    return error * (std::min(speed_, gain * distance) / distance);
  }

  bool Reached(const Eigen::Vector3d& p, const Eigen::Vector3d& goal, double tolerance) const {
    return (goal - p).norm() < tolerance;
  }

  // Hatch: over the handle, down behind it, push along +x.
  Eigen::Vector3d Hatch(const Eigen::Vector3d& p) {
    const Eigen::Vector3d above(-0.035, lateral_, 0.105);
    const Eigen::Vector3d behind(-0.026, lateral_, 0.012);
    if (phase_ == 0 && Reached(p, above + jitter_, 0.01)) phase_ = 1;
    if (phase_ == 1 && Reached(p, behind + jitter_, 0.006)) phase_ = 2;
    if (phase_ == 0) return Towards(p, above + jitter_, options_.approach_gain);
    if (phase_ == 1) return Towards(p, behind + jitter_);
    // Push: cruise along +x, hold height and line.
    Eigen::Vector3d v = Towards(p, Eigen::Vector3d(p.x(), lateral_, 0.012) + jitter_);
    v.x() = speed_;
    return v;
  }

  // Drawer: above the gap between bar and front, down into it, pull along -x.
  Eigen::Vector3d Drawer(const Eigen::Vector3d& p) {
    const Eigen::Vector3d above(0.023, lateral_, 0.05);
    const Eigen::Vector3d in_gap(0.023, lateral_, -0.03);
    if (phase_ == 0 && Reached(p, above + jitter_, 0.008)) phase_ = 1;
    if (phase_ == 1 && Reached(p, in_gap + jitter_, 0.006)) phase_ = 2;
    if (phase_ == 0) return Towards(p, above + jitter_, options_.approach_gain);
    if (phase_ == 1) return Towards(p, in_gap + jitter_);
    Eigen::Vector3d v = Towards(p, Eigen::Vector3d(p.x(), lateral_, -0.03) + jitter_);
    v.x() = -speed_;
    return v;
  }

  // Door: onto the lever between lip and door, press past the latch, then
  // pull along the arc around the hinge while holding the lever down.
  Eigen::Vector3d Door(const Eigen::Vector3d& p, const Observation& o) {
    const Eigen::Vector3d above(-0.035, lateral_, 0.05);
    const Eigen::Vector3d pressed(-0.035, lateral_, -0.03);
    if (phase_ == 0 && Reached(p, above + jitter_, 0.008)) phase_ = 1;
    if (phase_ == 1 && o.auxiliary_joint > 0.38) phase_ = 2;
    if (phase_ == 0) return Towards(p, above + jitter_, options_.approach_gain);
    if (phase_ == 1) return Towards(p, pressed + jitter_);
    // Tangent of the circle about the hinge (object frame (0.01, 0.30), axis
    // -z) through the current position, plus a pull towards the lip side.
    const Eigen::Vector2d hinge(0.01, 0.30);
    const Eigen::Vector2d r = p.head<2>() - hinge;
    Eigen::Vector2d tangent(r.y(), -r.x());
    tangent.normalize();
    // The lip is on the outer side: keep a slight outward (-x in the door
    // frame) component so the finger stays against it.
    const double angle = o.object_joint;
    const Eigen::Vector2d door_outward(-std::cos(angle), std::sin(angle));
    Eigen::Vector3d v;
    v.head<2>() = speed_ * tangent + 0.2 * speed_ * door_outward;
    v.z() = 2.5 * (pressed.z() + jitter_.z() - p.z());
    return v;
  }

  Task task_;
  ScriptedDemonstratorOptions options_;
  RandomEngine rng_;
  double speed_ = 0.08;
  double smoothing_ = 0.25;
  double lateral_ = 0.0;
  Eigen::Vector3d jitter_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d command_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d noise_ = Eigen::Vector3d::Zero();
  int phase_ = 0;
};

}  // namespace

std::unique_ptr<EpisodeController> MakeScriptedDemonstrator(
    const MujocoTaskParameters& task, const ScriptedDemonstratorOptions& options) {
  if (!(options.speed.low > 0.0 && options.speed.low <= options.speed.high) ||
      !(options.smoothing_time.low >= 0.0 &&
        options.smoothing_time.low <= options.smoothing_time.high) ||
      !(options.waypoint_jitter >= 0.0) || !(options.velocity_noise >= 0.0) ||
      !(options.noise_correlation_time > 0.0) || !(options.control_period > 0.0) ||
      !(options.approach_gain > 0.0)) {
    throw InvalidArgument(
        "ScriptedDemonstratorOptions: speeds must be positive and ordered, smoothing times "
        "ordered and >= 0, jitter and noise >= 0, correlation time, period and approach "
        "gain > 0");
  }
  if (task.name == "hatch") return std::make_unique<ScriptedDemonstrator>(Task::kHatch, options);
  if (task.name == "drawer") return std::make_unique<ScriptedDemonstrator>(Task::kDrawer, options);
  if (task.name == "door") return std::make_unique<ScriptedDemonstrator>(Task::kDoor, options);
  throw InvalidArgument("MakeScriptedDemonstrator: no demonstrator for task '" + task.name + "'");
}

ScriptedDemonstratorOptions DefaultDemonstratorOptions(std::string_view task_name) {
  ScriptedDemonstratorOptions options;
  if (task_name == "hatch") {
    options.velocity_noise = 0.025;
    options.waypoint_jitter = 0.008;
  } else if (task_name == "drawer") {
    options.velocity_noise = 0.02;
    options.waypoint_jitter = 0.005;
  } else if (task_name == "door") {
    options.velocity_noise = 0.008;
    options.waypoint_jitter = 0.003;
    // A careful approach to the lever (slowing within ≈ 8 cm): with the fast
    // approach the fitted GMM's approach drift overshoots the lever into the
    // door for off-centre starts, which no bounded update repairs.
    options.approach_gain = 1.0;
  } else {
    throw InvalidArgument("DefaultDemonstratorOptions: no demonstrator for task '" +
                          std::string(task_name) + "'");
  }
  return options;
}

std::unique_ptr<EpisodeController> MakeScriptedDemonstrator(const MujocoTaskParameters& task) {
  return MakeScriptedDemonstrator(task, DefaultDemonstratorOptions(task.name));
}

}  // namespace boptgmm
