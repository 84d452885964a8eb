#pragma once
/// @file
/// The random-forest surrogate, configured as SMAC3's HPO facade does.

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "boptgmm/domain/random.h"

namespace boptgmm {

/// Forest settings; defaults are those of SMAC3's HyperparameterOptimizationFacade
/// (its random forest, smac.model.random_forest.RandomForest, as configured by
/// the facade's get_model: 10 trees, bootstrap, every feature at each split,
/// min 2 samples to split, min 1 per leaf, depth 2^20; SMAC3 docs,
/// https://automl.github.io/SMAC3/).
///
/// Trees are regression trees that minimise the squared error of y. A split
/// threshold lies at the midpoint between two neighbouring distinct sorted
/// values of the feature (pyrfr draws it uniformly between them; the midpoint
/// keeps a tree a function of its bootstrap sample alone). A candidate
/// replaces the best split so far only if its gain is larger by a relative
/// 1e-10, so ties (up to rounding) go to the first feature considered (the
/// lowest index when all are), then the lowest threshold. A node whose
/// targets are all equal becomes a leaf, as splitting it could not change any
/// prediction.
struct RandomForestOptions {
  /// ≥ 1.
  int num_trees = 10;
  /// Bootstrap N samples with replacement per tree (else each tree sees all).
  /// Repeated samples count with their multiplicity everywhere (split
  /// criterion, sample counts, leaf means).
  bool bootstrap = true;
  /// Fraction of features considered at every split, in (0, 1]; a node draws
  /// max(1, floor(ratio·D)) features without replacement (1 = all, no draws).
  double max_features_ratio = 1.0;
  /// A node with fewer samples than this is a leaf. ≥ 1 (a node needs two
  /// distinct inputs to split at all).
  int min_samples_split = 2;
  /// Each child of a split keeps at least this many samples. ≥ 1.
  int min_samples_leaf = 1;
  /// Longest root-to-leaf path in edges. ≥ 1.
  int max_depth = 1 << 20;
  /// Leaf values are log costs: a tree predicts ln(mean(exp(y_leaf)) + 1e-10)
  /// (evaluated without overflow); otherwise a tree predicts mean(y_leaf).
  bool log_y = true;

  /// True when every field is in range; otherwise false with a message
  /// naming the offending field in *error (if error is non-null).
  bool IsValid(std::string* error) const;
};

/// Mean and population variance of the per-tree predictions (variance ≥ 1e-10).
struct ForestPrediction {
  double mean = 0.0;
  double variance = 0.0;
};

/// An immutable fitted forest. Copyable (shares its trees), thread-safe to
/// predict from. A default-constructed forest is empty: input_dim() and
/// num_trees() are 0 and predicting throws.
class RandomForest {
 public:
  /// Fits on inputs x (N × D, scaled to the unit cube; any finite values
  /// work) and targets y (N). Draws one value from `rng`; tree t then uses
  /// its own engine seeded with DeriveSeed(that value, t), so the forest is a
  /// function of the engine state, the data and the options.
  /// @throws InvalidArgument for N = 0, D = 0, size mismatch, non-finite
  ///         values or invalid options.
  static RandomForest Fit(const Eigen::MatrixXd& x, const Eigen::VectorXd& y,
                          const RandomForestOptions& options, RandomEngine& rng);

  int input_dim() const;
  int num_trees() const;
  /// Total node count over all trees (a size diagnostic).
  int num_nodes() const;

  /// Prediction at one point (length D). Does not allocate when x is
  /// contiguous (a VectorXd or a column; a row of a column-major matrix is
  /// copied by Eigen::Ref). A NaN coordinate goes to the left child.
  /// @throws InvalidArgument for an empty forest or x.size() ≠ D.
  ForestPrediction Predict(const Eigen::Ref<const Eigen::VectorXd>& x) const;
  /// Predictions at every row of x (M × D) into mean and variance (resized to
  /// M); identical to calling Predict on each row.
  /// @throws InvalidArgument for an empty forest, x.cols() ≠ D or null outputs.
  void PredictMany(const Eigen::MatrixXd& x, Eigen::VectorXd* mean,
                   Eigen::VectorXd* variance) const;

 private:
  struct Trees;
  std::shared_ptr<const Trees> trees_;
};

}  // namespace boptgmm
