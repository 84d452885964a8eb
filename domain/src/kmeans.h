#pragma once
// Private to FitGmm: the k-means start of each EM initialisation.

#include <vector>

#include <Eigen/Core>

#include "boptgmm/domain/random.h"
#include "em_kernels.h"

namespace boptgmm::em_internal {

// Greedy k-means++ seeding and Lloyd iterations over the N samples of one
// fit, in centred (and optionally per-column standardised) coordinates.
// Holds its buffers, sized once, so restarts reuse them; not copyable (the
// buffers are large and a copy would be a mistake).
class KMeans {
 public:
  // Prepares k-means over the rows of `samples` (N×D, N >= k) for k clusters.
  // `n_padded` is N rounded up to whole tiles (the kernels' layout);
  // `standardise` scales every column to unit variance
  // (EmOptions::standardise_init); `nearest_centres` is the assignment kernel.
  KMeans(const Eigen::MatrixXd& samples, Eigen::Index n_padded, Eigen::Index k, bool standardise,
         NearestCentresKernel nearest_centres);
  KMeans(const KMeans&) = delete;
  KMeans& operator=(const KMeans&) = delete;

  // k-means++ seeds and Lloyd refinement for one restart; the clusters are
  // then numbered by their lowest sample index (empty ones last), so equal
  // partitions give equal labels and centres whatever the seeding order.
  // Seeding borrows three of the caller's buffers that are free between EM
  // runs (fewer fresh pages per fit): `cumulative` (N doubles) and two
  // per-sample vectors of n_padded entries; all three are overwritten.
  void Run(RandomEngine& rng, double* cumulative, Eigen::VectorXd& best_distances,
           Eigen::VectorXd& candidate_distances);

  // The result of the last Run: the whole input of EM's start.
  const std::vector<Eigen::Index>& labels() const { return labels_; }
  // D×K, in k-means coordinates ((x − offset) / scale).
  const Eigen::MatrixXd& centres() const { return centres_; }
  // The column means and the scales (1, or the column standard deviations).
  const Eigen::VectorXd& offset() const { return offset_; }
  const Eigen::VectorXd& scale() const { return scale_; }

 private:
  void SeedCentres(RandomEngine& rng, double* cumulative, Eigen::VectorXd& best_distances,
                   Eigen::VectorXd& candidate_distances);
  void RefineCentres();
  bool AssignLabels();
  void SquaredDistances(const double* c, Eigen::VectorXd& out) const;

  const Eigen::Index n_;
  const Eigen::Index n_padded_;
  const Eigen::Index d_;
  const Eigen::Index k_;
  NearestCentresKernel nearest_centres_;

  Eigen::VectorXd offset_;               // column means
  Eigen::VectorXd scale_;                // 1, or the column standard deviations (1 if constant)
  Eigen::MatrixXd standardised_padded_;  // N×D (x − offset) / scale, padded to whole tiles
  Eigen::VectorXd assign_label_;
  Eigen::MatrixXd centres_;           // D×K
  Eigen::VectorXd candidate_centre_;  // D: a seeding candidate's coordinates
  // Squared distance of every padded sample to its nearest centre (sums use the first N).
  Eigen::VectorXd closest_;
  std::vector<Eigen::Index> labels_;
};

}  // namespace boptgmm::em_internal
