#include "boptgmm/domain/rollout.h"

#include <cmath>
#include <sstream>
#include <string>

#include "boptgmm/domain/errors.h"

namespace boptgmm {
namespace {

[[noreturn]] void Fail(const std::string& what) { throw InvalidArgument("Rollout: " + what); }

std::string Format(double value) {
  std::ostringstream out;
  out.precision(17);
  out << value;
  return out.str();
}

}  // namespace

RolloutResult Rollout(const GmrPolicy& policy, const Eigen::Ref<const Eigen::VectorXd>& start,
                      const RolloutOptions& options) {
  const int d = policy.state_dim();
  if (start.size() != d) {
    Fail("start has length " + std::to_string(start.size()) + ", expected " + std::to_string(d));
  }
  if (!start.allFinite()) Fail("start is not finite");
  if (!(std::isfinite(options.dt) && options.dt > 0.0)) {
    Fail("dt must be finite and > 0, got " + Format(options.dt));
  }
  if (options.steps < 1) Fail("steps must be >= 1, got " + std::to_string(options.steps));
  if (!(std::isfinite(options.stop_speed) && options.stop_speed >= 0.0)) {
    Fail("stop_speed must be finite and >= 0, got " + Format(options.stop_speed));
  }

  RolloutResult result;
  result.states.resize(options.steps + 1, d);
  result.states.row(0) = start.transpose();
  GmrWorkspace workspace = policy.MakeWorkspace();
  Eigen::VectorXd state = start;
  Eigen::VectorXd velocity(d);
  Eigen::VectorXd next(d);

  // velocity always holds f(state) of the current last row.
  static_cast<void>(policy.Evaluate(state, workspace, velocity));
  int step = 0;
  while (step < options.steps) {
    if (options.stop_speed > 0.0 && velocity.norm() < options.stop_speed) break;
    next = state + options.dt * velocity;
    if (!next.allFinite()) {
      result.diverged = true;
      break;
    }
    state = next;
    ++step;
    result.states.row(step) = state.transpose();
    static_cast<void>(policy.Evaluate(state, workspace, velocity));
  }
  if (step < options.steps) result.states.conservativeResize(step + 1, d);
  result.steps_run = step;
  result.final_speed = velocity.norm();
  return result;
}

}  // namespace boptgmm
