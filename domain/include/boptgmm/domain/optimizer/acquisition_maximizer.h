#pragma once
/// @file
/// SMAC's acquisition maximiser: local search from good start points plus
/// sorted uniform random candidates, over the unit cube (or a box inside it).
///
/// The surface to maximise is injected (AcquisitionSurface), so the maximiser
/// can be tested on a surface with a known maximum and reused by every
/// strategy; ForestAcquisition is the random-forest EI surface BO uses.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "boptgmm/domain/optimizer/acquisition.h"
#include "boptgmm/domain/optimizer/random_forest.h"
#include "boptgmm/domain/random.h"

namespace boptgmm {

/// A score over unit-cube points; larger is better. Implementations must be
/// deterministic (same points → same scores).
class AcquisitionSurface {
 public:
  virtual ~AcquisitionSurface() = default;
  /// Scores every row of `points` (M × D, unit cube) into `scores` (resized to M).
  virtual void Score(const Eigen::MatrixXd& points, Eigen::VectorXd* scores) const = 0;
};

/// The BO acquisition over a fitted forest: AcquisitionScore(kind, η, μ, σ)
/// with μ, σ² the forest's prediction (on encoded log costs) and η the
/// incumbent's predicted value. Holds a reference: the forest must outlive it.
class ForestAcquisition final : public AcquisitionSurface {
 public:
  ForestAcquisition(const RandomForest& forest, AcquisitionKind kind, double eta)
      : forest_(forest), kind_(kind), eta_(eta) {}
  void Score(const Eigen::MatrixXd& points, Eigen::VectorXd* scores) const override;

 private:
  const RandomForest& forest_;
  AcquisitionKind kind_;
  double eta_;
};

/// What a neighbour drawn outside the search region becomes.
enum class NeighbourBoundary {
  /// Draw again (ConfigSpace's rule for float parameters, hence SMAC's).
  kResample,
  /// Clip to the region's face.
  kClip,
};

/// Settings of the maximiser. Defaults are those of SMAC3's
/// HyperparameterOptimizationFacade (its LocalAndSortedRandomSearch; SMAC3
/// docs, https://automl.github.io/SMAC3/) except where noted.
struct AcquisitionMaximizerOptions {
  /// Uniform random candidates scored and sorted (SMAC ≥ 2.1: 10 000).
  int num_random_candidates = 10000;
  /// The best random candidates also start a local search (SMAC 2.x: 10).
  int num_random_starts = 10;
  /// One-coordinate neighbours per dimension in a neighbourhood (SMAC: 4).
  int neighbours_per_dimension = 4;
  /// Standard deviation of a neighbour's step, as a fraction of the region's
  /// width in that coordinate (SMAC: 0.2 of the unit interval).
  double neighbour_stddev = 0.2;
  NeighbourBoundary boundary = NeighbourBoundary::kResample;
  /// A local search ends after this many neighbourhoods were exhausted
  /// without a strict improvement (SMAC's n_steps_plateau_walk: 10).
  int plateau_steps = 10;
  /// Upper bound on a local search's improving moves; 0 = none (SMAC: none).
  int max_steps = 0;
  /// Upper bound on the neighbours one local search scores; 0 = none (SMAC:
  /// none). Bounds the cost of a search in high dimensions: SMAC's rule
  /// scores ≥ plateau_steps·neighbours_per_dimension·D neighbours per search
  /// (2 000 at D = 50); the cap binds only above D ≈ 12.
  int max_neighbour_evaluations = 300;
  /// Neighbours are scored in batches that start at batch_min, double after a
  /// batch without improvement and are capped at batch_max (SMAC: 2 and 64).
  int batch_min = 2;
  int batch_max = 64;

  bool IsValid(std::string* error) const;
};

/// Where a candidate came from.
enum class CandidateSource { kRandom, kLocalSearch };

/// One scored candidate in the unit cube.
struct ScoredCandidate {
  Eigen::VectorXd unit;
  double score = 0.0;
  CandidateSource source = CandidateSource::kRandom;
};

/// A box inside the unit cube that candidates and neighbours are confined to
/// (the whole cube by default; a trust region otherwise).
struct UnitRegion {
  Eigen::VectorXd lower;
  Eigen::VectorXd upper;
  /// [0, 1]^dims.
  static UnitRegion Cube(int dims);
};

/// Counts of the work one maximisation did.
struct MaximizerSummary {
  int score_evaluations = 0;
  int local_searches = 0;
  int improving_moves = 0;
};

/// Maximises a surface by SMAC's "local and sorted random search".
/// Immutable and copyable.
class AcquisitionMaximizer {
 public:
  /// @throws InvalidArgument if `options` is invalid.
  explicit AcquisitionMaximizer(AcquisitionMaximizerOptions options);

  const AcquisitionMaximizerOptions& options() const { return options_; }

  /// Scores `num_random_candidates` uniform points of `region`, then runs one
  /// local search from each start point (duplicates dropped) and from the
  /// best `num_random_starts` random candidates. Returns the local-search end
  /// points and the best random candidates (at most `max_returned` in all),
  /// sorted by decreasing score; among equal scores random candidates come
  /// first, then local-search results in start order (SMAC's order, which
  /// keeps proposals random while the surface is flat).
  /// @param start_points  unit points inside `region` (e.g. the best
  ///        evaluated configurations by score and by predicted cost).
  /// @throws InvalidArgument for a region or start point of the wrong size or
  ///         a start point outside the region.
  std::vector<ScoredCandidate> Maximize(const AcquisitionSurface& surface,
                                        const std::vector<Eigen::VectorXd>& start_points,
                                        const UnitRegion& region, int max_returned,
                                        RandomEngine& rng, MaximizerSummary* summary = nullptr) const;

 private:
  AcquisitionMaximizerOptions options_;
};

}  // namespace boptgmm
