#include "kmeans.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numeric>
#include <vector>

namespace boptgmm::em_internal {
namespace {

// Lloyd iterations stop when no label changes; this cap only bounds
// pathological cycling.
constexpr int kMaxLloydIterations = 100;

}  // namespace

KMeans::KMeans(const Eigen::MatrixXd& samples, Eigen::Index n_padded, Eigen::Index k,
               bool standardise, NearestCentresKernel nearest_centres)
    : n_(samples.rows()),
      n_padded_(n_padded),
      d_(samples.cols()),
      k_(k),
      nearest_centres_(nearest_centres),
      candidate_centre_(d_),
      closest_(n_padded_),
      labels_(static_cast<std::size_t>(n_)) {
  // k-means runs on centred coordinates, optionally scaled to unit variance
  // per column (EmOptions::standardise_init).
  offset_ = samples.colwise().mean().transpose();
  scale_.setOnes(d_);
  if (standardise) {
    scale_ = ((samples.rowwise() - offset_.transpose()).colwise().squaredNorm().transpose() /
              static_cast<double>(n_))
                 .cwiseSqrt();
    for (Eigen::Index i = 0; i < d_; ++i) {
      if (!(scale_(i) > 0.0)) scale_(i) = 1.0;  // a constant column
    }
  }
  // Padding rows repeat the last sample; the kernels' results for them are ignored.
  standardised_padded_.resize(n_padded_, d_);
  standardised_padded_.topRows(n_) = (samples.rowwise() - offset_.transpose()).array().rowwise() /
                                     scale_.transpose().array();
  for (Eigen::Index n = n_; n < n_padded_; ++n) {
    standardised_padded_.row(n) = standardised_padded_.row(n_ - 1);
  }
  assign_label_.resize(n_padded_);
}

void KMeans::Run(RandomEngine& rng, double* cumulative, Eigen::VectorXd& best_distances,
                 Eigen::VectorXd& candidate_distances) {
  SeedCentres(rng, cumulative, best_distances, candidate_distances);
  RefineCentres();
  std::vector<Eigen::Index> renumber(static_cast<std::size_t>(k_), Eigen::Index{-1});
  Eigen::Index next = 0;
  for (const Eigen::Index label : labels_) {
    Eigen::Index& target = renumber[static_cast<std::size_t>(label)];
    if (target < 0) target = next++;
  }
  for (Eigen::Index& target : renumber) {
    if (target < 0) target = next++;
  }
  const Eigen::MatrixXd seeded = centres_;
  for (Eigen::Index k = 0; k < k_; ++k) {
    centres_.col(renumber[static_cast<std::size_t>(k)]) = seeded.col(k);
  }
  for (Eigen::Index& label : labels_) label = renumber[static_cast<std::size_t>(label)];
}

// Greedy k-means++ (Arthur & Vassilvitskii, with scikit-learn's
// 2 + ⌊ln K⌋ candidates per centre): each new centre is drawn with
// probability proportional to the squared distance to the nearest chosen
// centre, keeping the candidate that lowers the total the most.
// The running sums live in `cumulative`, the candidates' distances in the
// two borrowed per-sample vectors.
void KMeans::SeedCentres(RandomEngine& rng, double* const cumulative,
                         Eigen::VectorXd& best_distances, Eigen::VectorXd& candidate_distances) {
  centres_.resize(d_, k_);
  const int trials = 2 + static_cast<int>(std::log(static_cast<double>(k_)));
  const auto first = static_cast<Eigen::Index>(UniformIndex(rng, static_cast<std::uint64_t>(n_)));
  centres_.col(0) = standardised_padded_.row(first).transpose();
  SquaredDistances(centres_.col(0).data(), closest_);
  double potential = closest_.head(n_).sum();
  for (Eigen::Index c = 1; c < k_; ++c) {
    std::partial_sum(closest_.data(), closest_.data() + n_, cumulative);
    double best_potential = std::numeric_limits<double>::infinity();
    Eigen::Index best = 0;
    for (int t = 0; t < trials; ++t) {
      Eigen::Index candidate;
      if (potential > 0.0) {
        const double u = UniformUnit(rng) * cumulative[n_ - 1];
        candidate = std::upper_bound(cumulative, cumulative + n_, u) - cumulative;
        candidate = std::min(candidate, n_ - 1);
      } else {
        // Every sample coincides with a centre: any choice is as good.
        candidate =
            static_cast<Eigen::Index>(UniformIndex(rng, static_cast<std::uint64_t>(n_)));
      }
      candidate_centre_ = standardised_padded_.row(candidate).transpose();
      SquaredDistances(candidate_centre_.data(), candidate_distances);
      const double candidate_potential =
          candidate_distances.head(n_).cwiseMin(closest_.head(n_)).sum();
      if (candidate_potential < best_potential) {
        best_potential = candidate_potential;
        best = candidate;
        best_distances.swap(candidate_distances);  // kept; the other is overwritten next
      }
    }
    centres_.col(c) = standardised_padded_.row(best).transpose();
    closest_.head(n_) = closest_.head(n_).cwiseMin(best_distances.head(n_));
    potential = closest_.head(n_).sum();
  }
}

// Lloyd iterations until no label changes (scikit-learn runs k-means to
// convergence too). An emptied cluster moves to the sample farthest from
// its centre, as scikit-learn's k-means does, unless every sample sits on a
// centre already (fewer distinct samples than K).
void KMeans::RefineCentres() {
  std::vector<Eigen::Index> counts(static_cast<std::size_t>(k_));
  std::fill(labels_.begin(), labels_.end(), Eigen::Index{-1});
  for (int iteration = 0; iteration < kMaxLloydIterations; ++iteration) {
    if (!AssignLabels()) return;

    std::fill(counts.begin(), counts.end(), 0);
    centres_.setZero();
    for (Eigen::Index n = 0; n < n_; ++n) {
      const Eigen::Index label = labels_[static_cast<std::size_t>(n)];
      centres_.col(label) += standardised_padded_.row(n).transpose();
      ++counts[static_cast<std::size_t>(label)];
    }
    for (Eigen::Index k = 0; k < k_; ++k) {
      if (counts[static_cast<std::size_t>(k)] > 0) continue;
      Eigen::Index farthest = -1;
      double distance = 0.0;
      for (Eigen::Index n = 0; n < n_; ++n) {
        const auto label = static_cast<std::size_t>(labels_[static_cast<std::size_t>(n)]);
        if (counts[label] > 1 && closest_(n) > distance) {
          distance = closest_(n);
          farthest = n;
        }
      }
      if (farthest < 0) continue;  // every sample sits on a centre already
      const Eigen::Index old = labels_[static_cast<std::size_t>(farthest)];
      centres_.col(old) -= standardised_padded_.row(farthest).transpose();
      --counts[static_cast<std::size_t>(old)];
      labels_[static_cast<std::size_t>(farthest)] = k;
      counts[static_cast<std::size_t>(k)] = 1;
      centres_.col(k) = standardised_padded_.row(farthest).transpose();
      closest_(farthest) = 0.0;
    }
    for (Eigen::Index k = 0; k < k_; ++k) {
      const Eigen::Index count = counts[static_cast<std::size_t>(k)];
      if (count > 0) centres_.col(k) /= static_cast<double>(count);
    }
  }
  // The cap was hit: make the labels match the final centres.
  AssignLabels();
}

// Labels every sample with its nearest centre (ties to the lowest index) and
// sets closest_ to the squared distance; returns whether any label changed.
bool KMeans::AssignLabels() {
  nearest_centres_(standardised_padded_.data(), n_padded_, d_, centres_.data(), k_,
                   closest_.data(), assign_label_.data());
  bool changed = false;
  for (Eigen::Index n = 0; n < n_; ++n) {
    const auto label = static_cast<Eigen::Index>(assign_label_(n));
    Eigen::Index& current = labels_[static_cast<std::size_t>(n)];
    changed = changed || label != current;
    current = label;
  }
  return changed;
}

// out(n) = ‖x_n − c‖² for the first N entries (the D coordinates at c).
// Column passes, not the assignment kernel with one centre: that was slower here.
void KMeans::SquaredDistances(const double* c, Eigen::VectorXd& out) const {
  auto head = out.head(n_).array();
  head.setZero();
  for (Eigen::Index i = 0; i < d_; ++i) {
    head += (standardised_padded_.col(i).head(n_).array() - c[i]).square();
  }
}

}  // namespace boptgmm::em_internal
