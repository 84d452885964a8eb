#pragma once
// A random mixture shaped like a fitted skill, shared by the GMR tests and
// the GMR benchmark so that both exercise the same kind of model.

#include <vector>

#include <Eigen/Core>

#include "boptgmm/domain/gmm.h"
#include "boptgmm/domain/random.h"

namespace boptgmm::testing {

/// A random full-covariance mixture over [s, ṡ]: state means in a 20 cm box,
/// component scales from 1 cm to 5 cm, random correlations between s and ṡ.
inline Gmm RandomSkillGmm(RandomEngine& rng, int num_components, int state_dim) {
  const int d = 2 * state_dim;
  Eigen::VectorXd weights(num_components);
  std::vector<Eigen::VectorXd> means;
  std::vector<Eigen::MatrixXd> covariances;
  for (int k = 0; k < num_components; ++k) {
    weights(k) = 0.2 + UniformUnit(rng);
    Eigen::VectorXd mean(d);
    for (int i = 0; i < d; ++i) mean(i) = 0.2 * UniformUnit(rng) - 0.1;
    const double scale = 0.01 + 0.04 * UniformUnit(rng);
    Eigen::MatrixXd factor(d, d);
    for (int i = 0; i < d; ++i) {
      for (int j = 0; j < d; ++j) factor(i, j) = scale * StandardNormal(rng);
    }
    Eigen::MatrixXd covariance = factor * factor.transpose();
    covariance.diagonal().array() += 0.1 * scale * scale;
    means.push_back(mean);
    covariances.push_back(covariance);
  }
  weights /= weights.sum();
  return Gmm(weights, means, covariances, state_dim);
}

}  // namespace boptgmm::testing
