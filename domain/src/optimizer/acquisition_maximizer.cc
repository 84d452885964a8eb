#include "boptgmm/domain/optimizer/acquisition_maximizer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>
#include <utility>

#include "boptgmm/domain/errors.h"

namespace boptgmm {
namespace {

// A score that cannot win: NaN from a broken surface must never be proposed.
double Sanitised(double score) {
  return std::isnan(score) ? -std::numeric_limits<double>::infinity() : score;
}

// Resampling gives up after this many draws outside the region and clips
// instead; with the default step (0.2 of the width) it is never reached, but
// it keeps a degenerate configuration from looping.
constexpr int kMaxResampleDraws = 100;

struct Neighbour {
  int dim;
  double value;
};

// One local search, advanced in lock-step with the others so that all their
// neighbours are scored in one batch.
struct LocalSearch {
  Eigen::VectorXd current;
  double score = 0.0;
  RandomEngine rng;
  // The current neighbourhood: coordinates in random order, each expanded
  // into its neighbours only when the search gets there (a search that
  // improves early never pays for the rest).
  std::vector<int> order;
  std::size_t next_dim = 0;
  std::vector<Neighbour> generated;
  std::size_t generated_used = 0;
  bool has_equal = false;
  Neighbour equal{0, 0.0};
  int plateaus = 0;
  int moves = 0;
  int evaluations = 0;
  int batch = 2;
  bool active = true;

  bool exhausted() const { return next_dim == order.size() && generated_used == generated.size(); }
};

// Starts SMAC's one-exchange neighbourhood of the current point.
void ResetNeighbourhood(const UnitRegion& region, LocalSearch* search) {
  search->order.clear();
  for (int d = 0; d < static_cast<int>(search->current.size()); ++d) {
    if (region.upper[d] > region.lower[d]) search->order.push_back(d);
  }
  for (std::size_t i = search->order.size(); i > 1; --i) {
    const std::size_t j = static_cast<std::size_t>(UniformIndex(search->rng, i));
    std::swap(search->order[i - 1], search->order[j]);
  }
  search->next_dim = 0;
  search->generated.clear();
  search->generated_used = 0;
}

// The next coordinate's neighbours_per_dimension Gaussian steps.
void ExpandNextCoordinate(const AcquisitionMaximizerOptions& options, const UnitRegion& region,
                          LocalSearch* search) {
  const int d = search->order[search->next_dim++];
  const double lo = region.lower[d];
  const double hi = region.upper[d];
  const double centre = search->current[d];
  const double stddev = options.neighbour_stddev * (hi - lo);
  for (int k = 0; k < options.neighbours_per_dimension; ++k) {
    double value = centre + stddev * StandardNormal(search->rng);
    if (options.boundary == NeighbourBoundary::kResample) {
      int draws = 1;
      while ((value < lo || value > hi) && draws < kMaxResampleDraws) {
        value = centre + stddev * StandardNormal(search->rng);
        ++draws;
      }
    }
    value = std::clamp(value, lo, hi);
    // A neighbour equal to the current point carries no information.
    if (value != centre) search->generated.push_back({d, value});
  }
}

// Up to `count` further neighbours of the current neighbourhood.
template <typename Sink>
std::size_t TakeNeighbours(const AcquisitionMaximizerOptions& options, const UnitRegion& region,
                           std::size_t count, LocalSearch* search, Sink&& sink) {
  while (search->generated.size() - search->generated_used < count &&
         search->next_dim < search->order.size()) {
    ExpandNextCoordinate(options, region, search);
  }
  const std::size_t take = std::min(count, search->generated.size() - search->generated_used);
  for (std::size_t k = 0; k < take; ++k) sink(search->generated[search->generated_used + k]);
  search->generated_used += take;
  if (search->generated_used == search->generated.size()) {
    search->generated.clear();
    search->generated_used = 0;
  }
  return take;
}

// Uniform points of the region, two coordinates per engine draw: 32 bits of
// resolution (2.3e-10 of the width) are plenty for candidates, and the draws
// are a third of the cost of scoring 10 000 candidates otherwise.
void FillUniform(const UnitRegion& region, RandomEngine& rng, Eigen::MatrixXd* points) {
  const Eigen::Index dims = points->cols();
  const Eigen::VectorXd width = region.upper - region.lower;
  std::uint64_t bits = 0;
  bool have_half = false;
  for (Eigen::Index r = 0; r < points->rows(); ++r) {
    for (Eigen::Index i = 0; i < dims; ++i) {
      std::uint32_t half;
      if (have_half) {
        half = static_cast<std::uint32_t>(bits);
      } else {
        bits = rng();
        half = static_cast<std::uint32_t>(bits >> 32);
      }
      have_half = !have_half;
      // Cell centres: strictly inside (0, 1).
      const double u = (static_cast<double>(half) + 0.5) * 0x1.0p-32;
      (*points)(r, i) = region.lower[i] + u * width[i];
    }
  }
}

void CheckRegion(const UnitRegion& region, int dims) {
  if (region.lower.size() != dims || region.upper.size() != dims) {
    std::ostringstream message;
    message << "AcquisitionMaximizer: region bounds have " << region.lower.size() << " and "
            << region.upper.size() << " entries, expected " << dims;
    throw InvalidArgument(message.str());
  }
  for (int i = 0; i < dims; ++i) {
    const double lo = region.lower[i];
    const double hi = region.upper[i];
    if (!(lo >= 0.0 && hi <= 1.0 && lo <= hi)) {
      std::ostringstream message;
      message << "AcquisitionMaximizer: region coordinate " << i << " is [" << lo << ", " << hi
              << "], which is not a non-empty interval inside [0, 1]";
      throw InvalidArgument(message.str());
    }
  }
}

}  // namespace

void ForestAcquisition::Score(const Eigen::MatrixXd& points, Eigen::VectorXd* scores) const {
  Eigen::VectorXd mean;
  Eigen::VectorXd variance;
  forest_.PredictMany(points, &mean, &variance);
  scores->resize(points.rows());
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    (*scores)[i] = AcquisitionScore(kind_, eta_, mean[i], std::sqrt(variance[i]));
  }
}

bool AcquisitionMaximizerOptions::IsValid(std::string* error) const {
  std::ostringstream message;
  if (num_random_candidates < 0) message << "num_random_candidates " << num_random_candidates << " < 0; ";
  if (num_random_starts < 0) message << "num_random_starts " << num_random_starts << " < 0; ";
  if (num_random_starts > num_random_candidates) {
    message << "num_random_starts " << num_random_starts << " > num_random_candidates "
            << num_random_candidates << "; ";
  }
  if (neighbours_per_dimension < 1) {
    message << "neighbours_per_dimension " << neighbours_per_dimension << " < 1; ";
  }
  if (!(neighbour_stddev > 0.0 && std::isfinite(neighbour_stddev))) {
    message << "neighbour_stddev " << neighbour_stddev << " is not positive and finite; ";
  }
  if (plateau_steps < 1) message << "plateau_steps " << plateau_steps << " < 1; ";
  if (max_steps < 0) message << "max_steps " << max_steps << " < 0; ";
  if (max_neighbour_evaluations < 0) {
    message << "max_neighbour_evaluations " << max_neighbour_evaluations << " < 0; ";
  }
  if (batch_min < 1 || batch_max < batch_min) {
    message << "batch sizes [" << batch_min << ", " << batch_max << "] are not 1 <= min <= max; ";
  }
  const std::string text = message.str();
  if (error != nullptr) *error = text;
  return text.empty();
}

UnitRegion UnitRegion::Cube(int dims) {
  return UnitRegion{Eigen::VectorXd::Zero(dims), Eigen::VectorXd::Ones(dims)};
}

AcquisitionMaximizer::AcquisitionMaximizer(AcquisitionMaximizerOptions options)
    : options_(std::move(options)) {
  std::string error;
  if (!options_.IsValid(&error)) {
    throw InvalidArgument("AcquisitionMaximizerOptions: " + error);
  }
}

std::vector<ScoredCandidate> AcquisitionMaximizer::Maximize(
    const AcquisitionSurface& surface, const std::vector<Eigen::VectorXd>& start_points,
    const UnitRegion& region, int max_returned, RandomEngine& rng,
    MaximizerSummary* summary) const {
  const int dims = static_cast<int>(region.lower.size());
  CheckRegion(region, dims);
  if (dims == 0) throw InvalidArgument("AcquisitionMaximizer: the region has no dimensions");
  for (std::size_t s = 0; s < start_points.size(); ++s) {
    const Eigen::VectorXd& p = start_points[s];
    bool inside = p.size() == dims;
    for (int i = 0; inside && i < dims; ++i) {
      inside = p[i] >= region.lower[i] && p[i] <= region.upper[i];
    }
    if (!inside) {
      std::ostringstream message;
      message << "AcquisitionMaximizer: start point " << s << " (" << p.size()
              << " entries) is not inside the " << dims << "-dimensional region";
      throw InvalidArgument(message.str());
    }
  }
  MaximizerSummary local_summary;

  // Sorted random search.
  const int num_random = options_.num_random_candidates;
  Eigen::MatrixXd random_points(num_random, dims);
  FillUniform(region, rng, &random_points);
  Eigen::VectorXd random_scores;
  if (num_random > 0) surface.Score(random_points, &random_scores);
  local_summary.score_evaluations += num_random;
  const int keep_random = std::min(num_random, std::max(options_.num_random_starts, max_returned));
  std::vector<int> random_order(num_random);
  std::iota(random_order.begin(), random_order.end(), 0);
  std::partial_sort(random_order.begin(), random_order.begin() + keep_random, random_order.end(),
                    [&](int a, int b) {
                      const double sa = Sanitised(random_scores[a]);
                      const double sb = Sanitised(random_scores[b]);
                      return sa > sb || (sa == sb && a < b);
                    });

  // Local-search starts: the given points, then the best random candidates;
  // exact duplicates are searched once.
  std::vector<Eigen::VectorXd> starts;
  auto add_start = [&starts](const Eigen::VectorXd& p) {
    for (const Eigen::VectorXd& q : starts) {
      if (q == p) return;
    }
    starts.push_back(p);
  };
  for (const Eigen::VectorXd& p : start_points) add_start(p);
  for (int k = 0; k < options_.num_random_starts && k < num_random; ++k) {
    add_start(random_points.row(random_order[k]).transpose());
  }

  std::vector<LocalSearch> searches(starts.size());
  if (!starts.empty()) {
    Eigen::MatrixXd start_matrix(static_cast<Eigen::Index>(starts.size()), dims);
    for (std::size_t s = 0; s < starts.size(); ++s) start_matrix.row(s) = starts[s].transpose();
    Eigen::VectorXd start_scores;
    surface.Score(start_matrix, &start_scores);
    local_summary.score_evaluations += static_cast<int>(starts.size());
    for (std::size_t s = 0; s < starts.size(); ++s) {
      LocalSearch& search = searches[s];
      search.current = starts[s];
      search.score = Sanitised(start_scores[s]);
      search.rng.seed(rng());
      search.batch = options_.batch_min;
      ResetNeighbourhood(region, &search);
    }
  }
  local_summary.local_searches = static_cast<int>(searches.size());

  // All active searches advance together: each contributes its next batch of
  // neighbours to one matrix, scored in a single call.
  struct Row {
    int search;
    Neighbour neighbour;
  };
  std::vector<Row> rows;
  Eigen::MatrixXd batch_points;
  Eigen::VectorXd batch_scores;
  while (true) {
    rows.clear();
    for (std::size_t s = 0; s < searches.size(); ++s) {
      LocalSearch& search = searches[s];
      if (!search.active) continue;
      std::size_t count = static_cast<std::size_t>(search.batch);
      if (options_.max_neighbour_evaluations > 0) {
        count = std::min<std::size_t>(count, options_.max_neighbour_evaluations - search.evaluations);
      }
      TakeNeighbours(options_, region, count, &search, [&](const Neighbour& neighbour) {
        rows.push_back({static_cast<int>(s), neighbour});
      });
    }
    if (rows.empty()) break;
    batch_points.resize(static_cast<Eigen::Index>(rows.size()), dims);
    for (std::size_t r = 0; r < rows.size(); ++r) {
      const LocalSearch& search = searches[rows[r].search];
      batch_points.row(r) = search.current.transpose();
      batch_points(r, rows[r].neighbour.dim) = rows[r].neighbour.value;
    }
    surface.Score(batch_points, &batch_scores);
    local_summary.score_evaluations += static_cast<int>(rows.size());

    // First strict improvement in a search's batch wins (the rest of its
    // batch is discarded, as in SMAC); equal scores are kept for plateau walks.
    std::size_t r = 0;
    while (r < rows.size()) {
      const int s = rows[r].search;
      LocalSearch& search = searches[s];
      bool improved = false;
      std::size_t taken = 0;
      for (; r < rows.size() && rows[r].search == s; ++r, ++taken) {
        if (improved) continue;
        const double score = Sanitised(batch_scores[r]);
        if (score > search.score) {
          search.current[rows[r].neighbour.dim] = rows[r].neighbour.value;
          search.score = score;
          improved = true;
        } else if (score == search.score && !search.has_equal) {
          search.has_equal = true;
          search.equal = rows[r].neighbour;
        }
      }
      search.evaluations += static_cast<int>(taken);
      if (improved) {
        ++search.moves;
        ++local_summary.improving_moves;
        search.has_equal = false;
        search.batch = options_.batch_min;
        if (options_.max_steps > 0 && search.moves >= options_.max_steps) {
          search.active = false;
        } else {
          ResetNeighbourhood(region, &search);
        }
      } else {
        search.batch = std::min(2 * search.batch, options_.batch_max);
        if (search.exhausted()) {
          // The neighbourhood is exhausted: walk onto the plateau if possible.
          if (search.has_equal) {
            search.current[search.equal.dim] = search.equal.value;
            search.has_equal = false;
          }
          ++search.plateaus;
          if (search.plateaus >= options_.plateau_steps) {
            search.active = false;
          } else {
            ResetNeighbourhood(region, &search);
          }
        }
      }
      if (options_.max_neighbour_evaluations > 0 &&
          search.evaluations >= options_.max_neighbour_evaluations) {
        search.active = false;
      }
    }
  }

  // Random candidates first so that, among equal scores, a flat surface still
  // yields random proposals; the sort is stable.
  std::vector<ScoredCandidate> result;
  const int random_returned = std::min(keep_random, std::max(max_returned, 0));
  result.reserve(static_cast<std::size_t>(random_returned) + searches.size());
  for (int k = 0; k < random_returned; ++k) {
    result.push_back({random_points.row(random_order[k]).transpose(),
                      Sanitised(random_scores[random_order[k]]), CandidateSource::kRandom});
  }
  for (const LocalSearch& search : searches) {
    result.push_back({search.current, search.score, CandidateSource::kLocalSearch});
  }
  std::stable_sort(result.begin(), result.end(),
                   [](const ScoredCandidate& a, const ScoredCandidate& b) {
                     return a.score > b.score;
                   });
  if (static_cast<int>(result.size()) > max_returned) result.resize(std::max(max_returned, 0));
  if (summary != nullptr) *summary = local_summary;
  return result;
}

}  // namespace boptgmm
