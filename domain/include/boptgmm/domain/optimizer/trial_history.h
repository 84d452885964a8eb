#pragma once
/// @file
/// The told trials of an optimisation run and the surrogate fitted to them.

#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "boptgmm/domain/optimizer/random_forest.h"

namespace boptgmm {

/// One told trial.
struct Trial {
  /// The evaluated point in box units, exactly as evaluated.
  Eigen::VectorXd x;
  /// The same point in the unit cube (SearchSpace::ToUnit(x)); the model's input.
  Eigen::VectorXd unit;
  /// The observed cost (lower is better); NaN for a failed trial.
  double cost = 0.0;
  /// The point could not be evaluated (e.g. an update the operator rejects).
  bool failed = false;
};

/// The told trials in order. Appending is the only mutation. Copyable.
class TrialHistory {
 public:
  explicit TrialHistory(int dims) : dims_(dims), unit_points_(0, dims) {}

  int dims() const { return dims_; }
  int size() const { return static_cast<int>(trials_.size()); }
  bool empty() const { return trials_.empty(); }
  const Trial& operator[](int i) const { return trials_[static_cast<std::size_t>(i)]; }
  const std::vector<Trial>& trials() const { return trials_; }

  /// Appends a trial; its unit point must have dims() entries (unchecked: the
  /// optimiser validates before calling).
  void Add(Trial trial);

  /// The unit points as rows of an N × D matrix.
  const Eigen::MatrixXd& unit_points() const { return unit_points_; }
  /// Number of trials that did not fail.
  int num_valid() const { return num_valid_; }
  /// Lowest cost among trials that did not fail (+∞ if there are none).
  double best_cost() const { return best_cost_; }
  /// Highest cost among trials that did not fail (−∞ if there are none).
  double worst_cost() const { return worst_cost_; }

  /// The costs the surrogate learns: a failed trial costs `failure_cost` if
  /// given, else the worst valid cost so far (0 if every trial failed).
  Eigen::VectorXd ModelCosts(const std::optional<double>& failure_cost) const;

 private:
  int dims_;
  std::vector<Trial> trials_;
  Eigen::MatrixXd unit_points_;
  int num_valid_ = 0;
  double best_cost_ = std::numeric_limits<double>::infinity();
  double worst_cost_ = -std::numeric_limits<double>::infinity();
};

/// The random-forest surrogate over a history: SMAC's log-scaled cost
/// encoding, a forest on the encoded costs, and its predictions at the
/// evaluated points.
struct Surrogate {
  RandomForest forest;
  /// Encoded log costs of the trials (EncodeCostsLogScaled of ModelCosts).
  Eigen::VectorXd encoded_costs;
  /// The forest's predicted mean at every trial's unit point.
  Eigen::VectorXd predicted_means;
  /// η: the lowest predicted mean over the evaluated points.
  double eta = 0.0;
  /// Index of the trial attaining η (the first one on ties).
  int eta_trial = 0;
};

/// Fits the surrogate to a non-empty history.
/// @throws InvalidArgument for an empty history or invalid forest options.
Surrogate FitSurrogate(const TrialHistory& history, const std::optional<double>& failure_cost,
                       const RandomForestOptions& options, std::uint64_t seed);

}  // namespace boptgmm
