#include "boptgmm/application/predict_velocities.h"

#include <sstream>

#include "boptgmm/domain/errors.h"

namespace boptgmm {

PredictionSummary EvaluateAtPoints(const GmrPolicy& policy, const Eigen::MatrixXd& points,
                                   Eigen::MatrixXd* velocities) {
  if (velocities == nullptr) throw InvalidArgument("EvaluateAtPoints: velocities is null");
  if (points.cols() != policy.state_dim()) {
    throw InvalidArgument("EvaluateAtPoints: points have " + std::to_string(points.cols()) +
                          " columns, the policy's state_dim is " +
                          std::to_string(policy.state_dim()));
  }
  velocities->resize(points.rows(), points.cols());
  GmrWorkspace workspace = policy.MakeWorkspace();
  Eigen::VectorXd s(points.cols());
  Eigen::VectorXd velocity(points.cols());
  PredictionSummary summary;
  summary.num_points = static_cast<int>(points.rows());
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    // Rows of a column-major matrix are strided; copy into a contiguous vector.
    s = points.row(i).transpose();
    const GmrStatus status = policy.Evaluate(s, workspace, velocity);
    if (status == GmrStatus::kInvalidInput) {
      std::ostringstream out;
      out.precision(17);
      out << "EvaluateAtPoints: point " << i << " is not finite: [" << s.transpose() << "]";
      throw InvalidArgument(out.str());
    }
    if (status == GmrStatus::kNearestComponentFallback) {
      ++summary.num_nearest_component_fallbacks;
    }
    // So far out that A_k s + b_k overflows: no velocity file may hold that.
    if (!velocity.allFinite()) {
      const Eigen::IOFormat list(Eigen::FullPrecision, Eigen::DontAlignCols, ", ", ", ");
      std::ostringstream out;
      out << "data row " << i + 1 << ": the policy's velocity at [" << s.transpose().format(list)
          << "] is not finite ([" << velocity.transpose().format(list)
          << "]); the point is outside the policy's numerical range";
      throw NumericalError(out.str());
    }
    velocities->row(i) = velocity.transpose();
  }
  return summary;
}

PredictionSummary PredictVelocities::Run() {
  const PolicyDocument document = store_.Load();
  const GmrPolicy policy(document.gmm);
  const Eigen::MatrixXd points = points_.Load(policy.state_dim());
  Eigen::MatrixXd velocities;
  PredictionSummary summary;
  try {
    summary = EvaluateAtPoints(policy, points, &velocities);
  } catch (const NumericalError& e) {
    throw NumericalError(points_.Describe() + ": " + e.what());
  }
  sink_.Write(velocities);
  return summary;
}

}  // namespace boptgmm
