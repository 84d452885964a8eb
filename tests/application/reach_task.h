#pragma once
// The reach task of the optimise suites: a point mass that must reach x >= 1
// from a seed-drawn start, and a hand-made GMR policy for it.

#include <vector>

#include <Eigen/Core>

#include "boptgmm/domain/gmm.h"
#include "boptgmm/domain/random.h"
#include "fake_environment.h"

namespace boptgmm::testing {

/// A point that moves by v·dt from a seed-drawn start; success when x >= 1
/// within the horizon. A policy whose attractor lies further out reaches it
/// sooner, so the means update can raise the success rate.
inline PointMassTask ReachTask() {
  return {.horizon = 45,
          .start =
              [](RandomEngine& rng) {
                return Eigen::Vector3d(0.5 * UniformUnit(rng), 0.2 * UniformUnit(rng) - 0.1,
                                       0.2 * UniformUnit(rng) - 0.1);
              },
          .outside = [](const Eigen::Vector3d& p) {
            return p.tail<2>().cwiseAbs().maxCoeff() > 0.3;
          }};
}

/// ṡ = −0.8 (s − g), g = (1.02, 0, 0), from components centred at `centres`
/// along x, equally weighted.
inline Gmm ReachPolicy(const std::vector<double>& centres = {0.3, 0.8}) {
  const Eigen::Matrix3d a = -0.8 * Eigen::Matrix3d::Identity();
  const Eigen::Vector3d goal(1.02, 0.0, 0.0);
  const Eigen::Matrix3d sigma_s = 0.05 * Eigen::Matrix3d::Identity();
  std::vector<Eigen::VectorXd> means;
  std::vector<Eigen::MatrixXd> covariances;
  for (const double x : centres) {
    const Eigen::Vector3d mu_s(x, 0.0, 0.0);
    Eigen::VectorXd mean(6);
    mean << mu_s, a * (mu_s - goal);
    Eigen::MatrixXd covariance(6, 6);
    covariance.topLeftCorner<3, 3>() = sigma_s;
    covariance.bottomLeftCorner<3, 3>() = a * sigma_s;
    covariance.topRightCorner<3, 3>() = (a * sigma_s).transpose();
    covariance.bottomRightCorner<3, 3>() =
        a * sigma_s * a.transpose() + 0.01 * Eigen::Matrix3d::Identity();
    means.push_back(mean);
    covariances.push_back(covariance);
  }
  const int k = static_cast<int>(centres.size());
  return Gmm(Eigen::VectorXd::Constant(k, 1.0 / k), means, covariances, 3);
}

}  // namespace boptgmm::testing
