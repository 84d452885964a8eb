#pragma once
/// @file
/// Standard optimisation test functions and the noisy binary task of
/// `bopt-gmm-bench optimizer`.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "boptgmm/domain/random.h"

namespace boptgmm::bench {

/// A deterministic function to minimise over a box.
struct TestFunction {
  std::string name;
  int dims = 0;
  Eigen::VectorXd lower;
  Eigen::VectorXd upper;
  /// The known global minimum (NaN if not tabulated for this dimension).
  double minimum = 0.0;
  std::function<double(const Eigen::VectorXd&)> value;
};

/// Branin (D = 2, [−5, 10] × [0, 15], f* = 0.397887), Hartmann3 / Hartmann6
/// ([0, 1]^D, f* = −3.86278 / −3.32237), Ackley ([−5, 10]^D, f* = 0), Levy
/// ([−10, 10]^D, f* = 0), Rosenbrock ([−5, 10]^D, f* = 0).
/// @throws InvalidArgument for an unknown name or a dimension the function
///         does not have (Branin 2, Hartmann3 3, Hartmann6 6; others ≥ 2).
TestFunction MakeTestFunction(const std::string& name, int dims);

/// Names MakeTestFunction knows.
std::vector<std::string> TestFunctionNames();

/// The noisy binary task that mimics BO of a robot skill: on the unit cube the
/// success probability is p(x) = exp(−‖x_A − x*_A‖² / (2·W²·A/6)) over A
/// coordinates drawn from the seed; x* = c + r·u/‖u‖ with c the centre
/// (the base policy), u uniform in [−1, 1]^A, and r such that p(c) = P.
/// An evaluation is the success fraction of `episodes` Bernoulli(p(x)) draws.
class NoisyBinaryTask {
 public:
  /// @throws InvalidArgument for dims < 1, active ∉ [1, dims], width ≤ 0,
  ///         p0 ∉ (0, 1) or episodes < 1.
  NoisyBinaryTask(int dims, double width, double p0, int active, int episodes,
                  std::uint64_t seed);

  int dims() const { return dims_; }
  int episodes() const { return episodes_; }
  const std::vector<int>& active_coordinates() const { return active_; }
  const Eigen::VectorXd& optimum() const { return optimum_; }

  /// p(x) for a point of the unit cube.
  double SuccessProbability(const Eigen::VectorXd& unit) const;
  /// The fraction of successes of `episodes` draws (the engine gives the draws).
  double Evaluate(const Eigen::VectorXd& unit, RandomEngine& rng) const;

 private:
  int dims_;
  int episodes_;
  double scale_;  // 2·W²·A/6
  std::vector<int> active_;
  Eigen::VectorXd optimum_;  // x*, all D coordinates (inactive ones at the centre)
};

}  // namespace boptgmm::bench
