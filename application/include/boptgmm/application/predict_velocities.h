#pragma once
/// @file
/// Use-case: evaluate a stored policy ṡ = f(s) at many states.

#include <Eigen/Core>

#include "boptgmm/application/ports/point_source.h"
#include "boptgmm/application/ports/policy_store.h"
#include "boptgmm/application/ports/velocity_sink.h"
#include "boptgmm/domain/gmr.h"

namespace boptgmm {

/// How an evaluation batch went.
struct PredictionSummary {
  /// Number of states evaluated.
  int num_points = 0;
  /// Evaluations that fell back to the nearest component (GmrStatus).
  int num_nearest_component_fallbacks = 0;
};

/// Evaluates `policy` at every row of `points` (N × state_dim) into the
/// same-shaped `velocities`, with the real-time Evaluate (so results equal
/// what a controller would compute, bit for bit).
/// @throws InvalidArgument when shapes disagree or a point is not finite
///         (naming the row).
/// @throws NumericalError "data row R: ..." (R = 1 + the row index) when a
///         point is so far out that the velocity overflows double range.
PredictionSummary EvaluateAtPoints(const GmrPolicy& policy, const Eigen::MatrixXd& points,
                                   Eigen::MatrixXd* velocities);

/// Loads a policy and points, evaluates the policy at each point and writes
/// the velocities, one row per point in input order. Holds references to its
/// ports, which must outlive it.
class PredictVelocities {
 public:
  PredictVelocities(PolicyStore& store, PointSource& points, VelocitySink& sink)
      : store_(store), points_(points), sink_(sink) {}

  /// @throws ExternalError from the ports.
  /// @throws InvalidArgument when the policy cannot be compiled for GMR.
  /// @throws NumericalError "<points>: data row R: ..." when the velocity at
  ///         a point is not finite; nothing is written then.
  PredictionSummary Run();

 private:
  PolicyStore& store_;
  PointSource& points_;
  VelocitySink& sink_;
};

}  // namespace boptgmm
