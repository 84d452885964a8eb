#include "boptgmm/domain/em.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>

#include "boptgmm/domain/errors.h"

namespace boptgmm {

bool EmOptions::IsValid(std::string* error) const {
  const auto fail = [error](const std::string& why) {
    if (error != nullptr) *error = why;
    return false;
  };
  std::ostringstream value;
  value.precision(17);
  if (num_components < 1) {
    return fail("num_components must be >= 1, got " + std::to_string(num_components));
  }
  if (max_iter < 1) return fail("max_iter must be >= 1, got " + std::to_string(max_iter));
  if (!(tol > 0.0) || !std::isfinite(tol)) {
    value << tol;
    return fail("tol must be finite and > 0, got " + value.str());
  }
  if (!(reg_covar >= 0.0) || !std::isfinite(reg_covar)) {
    value << reg_covar;
    return fail("reg_covar must be finite and >= 0, got " + value.str());
  }
  if (n_init < 1) return fail("n_init must be >= 1, got " + std::to_string(n_init));
  if (restart_selection != RestartSelection::kExhaustive &&
      restart_selection != RestartSelection::kRace) {
    return fail("restart_selection must be kExhaustive or kRace, got " +
                std::to_string(static_cast<int>(restart_selection)));
  }
  if (race_iterations < 1) {
    return fail("race_iterations must be >= 1, got " + std::to_string(race_iterations));
  }
  if (race_survivors < 1) {
    return fail("race_survivors must be >= 1, got " + std::to_string(race_survivors));
  }
  return true;
}

std::string EmSummary::Report() const {
  std::ostringstream out;
  out.precision(10);
  out << "EM " << (converged ? "converged" : "did NOT converge") << " after " << iterations
      << " iteration" << (iterations == 1 ? "" : "s") << " (best initialisation: #" << best_init
      << ")\n";
  out << "  mean log-likelihood: " << mean_log_likelihood << "\n";
  out << "  BIC: " << bic << "\n";
  out << "  AIC: " << aic << "\n";
  if (log_likelihood_trace.size() >= 2) {
    out << "  log-likelihood: " << log_likelihood_trace.front() << " (k-means start) -> "
        << log_likelihood_trace.back() << "\n";
  }
  return out.str();
}

namespace {

constexpr double kLogTwoPi = 1.8378770664093454835606594728112;
constexpr double kEpsilon = std::numeric_limits<double>::epsilon();
// Added to every component's responsibility mass before the weights are
// formed (as scikit-learn does), so no weight is exactly zero and log w_k stays finite.
constexpr double kWeightFloorMass = 10.0 * kEpsilon;
// Lloyd iterations of the k-means initialisation stop when no label changes;
// this cap only bounds pathological cycling.
constexpr int kMaxLloydIterations = 100;
// A Cholesky pivot L_ii² below (kNoiseFloor · max_n |x_ni|)² is rounding
// noise, not variance: the component has collapsed onto a subspace.
constexpr double kNoiseFloor = 64.0 * kEpsilon;

// ExpNonPositive's domain starts here; it returns 0 below about −707.7
// (where exp(x) < 2^−1021), so clamping arguments to it changes nothing.
constexpr double kExpClamp = -709.0;

// 2^(j/32) for j = 0..31, correctly rounded (computed with 60-digit decimal
// arithmetic), for the table-driven exp below.
alignas(16) constexpr double kExp2Table[32] = {
    0x1.0000000000000p+0, 0x1.059b0d3158574p+0, 0x1.0b5586cf9890fp+0, 0x1.11301d0125b51p+0,
    0x1.172b83c7d517bp+0, 0x1.1d4873168b9aap+0, 0x1.2387a6e756238p+0, 0x1.29e9df51fdee1p+0,
    0x1.306fe0a31b715p+0, 0x1.371a7373aa9cbp+0, 0x1.3dea64c123422p+0, 0x1.44e086061892dp+0,
    0x1.4bfdad5362a27p+0, 0x1.5342b569d4f82p+0, 0x1.5ab07dd485429p+0, 0x1.6247eb03a5585p+0,
    0x1.6a09e667f3bcdp+0, 0x1.71f75e8ec5f74p+0, 0x1.7a11473eb0187p+0, 0x1.82589994cce13p+0,
    0x1.8ace5422aa0dbp+0, 0x1.93737b0cdc5e5p+0, 0x1.9c49182a3f090p+0, 0x1.a5503b23e255dp+0,
    0x1.ae89f995ad3adp+0, 0x1.b7f76f2fb5e47p+0, 0x1.c199bdd85529cp+0, 0x1.cb720dcef9069p+0,
    0x1.d5818dcfba487p+0, 0x1.dfc97337b9b5fp+0, 0x1.ea4afa2a490dap+0, 0x1.f50765b6e4540p+0};

// exp(x) for x in [kExpClamp, 0] (callers clamp), within about 1.5 ulp,
// and exactly 0 where the result would fall below 2^−1021.
//
// Why not Eigen's exp: it returns subnormals (~5e-309) instead of 0 far
// below −709, and subnormal operands slow the M-step down many times over
// (x86 handles them in microcode); exact zeros also let Moments() skip
// samples. And it is about half as fast as this: the exp of every
// sample–component pair dominates the E-step. Written as plain arithmetic and
// integer bit operations without comparisons, so the compiler vectorises the
// loop calling it, with results that do not depend on the platform's libm.
inline double ExpNonPositive(double x) {
  constexpr double kThirtyTwoOverLn2 = 0x1.71547652b82fep+5;
  constexpr double kLn2Over32High = 0x1.62e42f0000000p-6;  // 24 bits: k·high is exact
  constexpr double kLn2Over32Low = 0x1.df473de6af279p-31;
  constexpr double kRoundShift = 0x1.8p52;  // adding it rounds to an integer
  // x = (32 m + j) ln2/32 + r with |r| <= ln2/64; the integer k = 32 m + j
  // sits in the low bits of `shifted`.
  const double shifted = x * kThirtyTwoOverLn2 + kRoundShift;
  const double k = shifted - kRoundShift;
  const double r = (x - k * kLn2Over32High) - k * kLn2Over32Low;
  // exp(r) by its Taylor series to r^7 (truncation < 5e-21 relative).
  double p = 1.0 / 5040.0;
  p = p * r + 1.0 / 720.0;
  p = p * r + 1.0 / 120.0;
  p = p * r + 1.0 / 24.0;
  p = p * r + 1.0 / 6.0;
  p = p * r + 0.5;
  p = p * r + 1.0;
  p = p * r + 1.0;
  // Offset k by 32·2048 so the word is non-negative (k >= −32 732 here),
  // then split it: j = k mod 32, m + 2048 = k div 32.
  const std::uint64_t word = std::bit_cast<std::uint64_t>(shifted) -
                             std::bit_cast<std::uint64_t>(kRoundShift) + 32 * 2048;
  const std::uint64_t j = word & 31;
  const std::uint64_t biased = (word >> 5) - 2048 + 1021;  // m + 1021, wraps when m < −1021
  const std::uint64_t keep = (biased >> 63) - 1;           // all ones when m >= −1021
  const double scale = std::bit_cast<double>((biased + 2) << 52);  // 2^m
  return std::bit_cast<double>(std::bit_cast<std::uint64_t>(p * kExp2Table[j] * scale) & keep);
}

// The kernels run over samples in tiles: kTile consecutive samples of one
// coordinate. The working copy of the samples is padded to whole tiles.
constexpr Eigen::Index kTile = 2;
using Tile = Eigen::Array<double, kTile, 1>;  // one SSE2 packet
static_assert(kTile == 2, "the zero-tile tests in Moments read two samples");
using TileScratch = std::vector<Tile, Eigen::aligned_allocator<Tile>>;

// Samples [start, start + kTile) of a column of the padded working copy.
inline Eigen::Map<const Tile, Eigen::Aligned16> LoadTile(const double* column,
                                                         Eigen::Index start) {
  return Eigen::Map<const Tile, Eigen::Aligned16>(column + start);
}

// Index of entry (i, j), j <= i, in a row-wise packed lower triangle; the
// triangle of a d×d matrix has Packed(d, 0) entries.
constexpr int Packed(int i, int j) { return i * (i + 1) / 2 + j; }

// Calls f(std::integral_constant<int, I>) for I = 0 .. N−1: straight-line
// code with constant indices, so small arrays of tiles become registers.
template <int N, typename F>
inline void ForEach(F&& f) {
  [&]<int... I>(std::integer_sequence<int, I...>) {
    (f(std::integral_constant<int, I>{}), ...);
  }(std::make_integer_sequence<int, N>{});
}

// The two inner loops of EM, one component at a time over all samples
// (column-major n×d data, n a multiple of kTile). kD > 0 is unrolled for that
// joint dimension (2, 4, 6 for |S| = 1, 2, 3); kD = 0 serves any d.
template <int kD>
struct Kernels {
  static constexpr int kPacked = Packed(kD, 0);

  // out[n] = log_norm − ½‖L⁻¹(x_n − μ)‖², the whitening done by forward
  // substitution with the lower Cholesky factor (column-major d×d).
  static void LogDensities(const double* x, Eigen::Index n, int /*d*/, const double* mean,
                           const double* factor, const double* inverse_pivots, double log_norm,
                           double* out, Tile* /*scratch*/) {
    // Constants broadcast once per call, read from memory in the loop.
    std::array<Tile, kD> mean_t;
    std::array<Tile, kD> inverse_t;
    std::array<Tile, kPacked> factor_t;
    for (int i = 0; i < kD; ++i) {
      mean_t[i] = Tile::Constant(mean[i]);
      inverse_t[i] = Tile::Constant(inverse_pivots[i]);
      for (int j = 0; j < i; ++j) factor_t[Packed(i, j)] = Tile::Constant(factor[i + j * kD]);
    }
    for (Eigen::Index start = 0; start < n; start += kTile) {
      std::array<Tile, kD> z;
      Tile norm = Tile::Zero();
      ForEach<kD>([&](auto i_constant) {
        constexpr int i = decltype(i_constant)::value;
        Tile zi = LoadTile(x + i * n, start) - mean_t[i];
        ForEach<i>([&](auto j_constant) {
          constexpr int j = decltype(j_constant)::value;
          zi -= factor_t[Packed(i, j)] * z[j];
        });
        zi *= inverse_t[i];
        norm += zi.square();
        z[i] = zi;
      });
      Eigen::Map<Tile, Eigen::Aligned16>(out + start) = log_norm - 0.5 * norm;
    }
  }

  // Weighted moments about `reference` in one pass, with y_n = x_n − reference:
  // *mass = Σ r_n, first = Σ r_n y_n (d), second = Σ r_n y_n y_nᵀ (packed lower).
  static void Moments(const double* x, Eigen::Index n, int /*d*/, const double* r,
                      const double* reference, double* mass, double* first, double* second,
                      Tile* /*scratch*/) {
    std::array<Tile, kD> reference_t;
    for (int i = 0; i < kD; ++i) reference_t[i] = Tile::Constant(reference[i]);
    Tile acc_mass = Tile::Zero();
    std::array<Tile, kD> acc_first;
    std::array<Tile, kPacked> acc_second;
    for (Tile& a : acc_first) a.setZero();
    for (Tile& a : acc_second) a.setZero();
    for (Eigen::Index start = 0; start < n; start += kTile) {
      // A tile without responsibility adds exact zeros: skip it.
      if (r[start] == 0.0 && r[start + 1] == 0.0) continue;
      const Tile rt = LoadTile(r, start);
      acc_mass += rt;
      std::array<Tile, kD> y;
      ForEach<kD>([&](auto i_constant) {
        constexpr int i = decltype(i_constant)::value;
        y[i] = LoadTile(x + i * n, start) - reference_t[i];
        const Tile w = rt * y[i];
        acc_first[i] += w;
        ForEach<i + 1>([&](auto j_constant) {
          constexpr int j = decltype(j_constant)::value;
          acc_second[Packed(i, j)] += w * y[j];
        });
      });
    }
    *mass = acc_mass.sum();
    for (int i = 0; i < kD; ++i) first[i] = acc_first[i].sum();
    for (int p = 0; p < kPacked; ++p) second[p] = acc_second[p].sum();
  }
};

// Any dimension: the same arithmetic in the same order as the unrolled
// kernels, with runtime loops and tiles in a heap scratch buffer.
template <>
struct Kernels<0> {
  static std::size_t ScratchTiles(int d) {
    return static_cast<std::size_t>(1 + 2 * d + Packed(d, 0));
  }

  static void LogDensities(const double* x, Eigen::Index n, int d, const double* mean,
                           const double* factor, const double* inverse_pivots, double log_norm,
                           double* out, Tile* scratch) {
    Tile* z = scratch;
    for (Eigen::Index start = 0; start < n; start += kTile) {
      Tile norm = Tile::Zero();
      for (int i = 0; i < d; ++i) {
        Tile zi = LoadTile(x + i * n, start) - mean[i];
        for (int j = 0; j < i; ++j) zi -= factor[i + j * d] * z[j];
        zi *= inverse_pivots[i];
        norm += zi.square();
        z[i] = zi;
      }
      Eigen::Map<Tile, Eigen::Aligned16>(out + start) = log_norm - 0.5 * norm;
    }
  }

  static void Moments(const double* x, Eigen::Index n, int d, const double* r,
                      const double* reference, double* mass, double* first, double* second,
                      Tile* scratch) {
    const int packed = Packed(d, 0);
    Tile* acc_mass = scratch;
    Tile* acc_first = acc_mass + 1;
    Tile* acc_second = acc_first + d;
    Tile* y = acc_second + packed;
    for (int p = 0; p < 1 + d + packed; ++p) acc_mass[p].setZero();
    for (Eigen::Index start = 0; start < n; start += kTile) {
      if (r[start] == 0.0 && r[start + 1] == 0.0) continue;
      const Tile rt = LoadTile(r, start);
      acc_mass[0] += rt;
      for (int i = 0; i < d; ++i) {
        y[i] = LoadTile(x + i * n, start) - reference[i];
        const Tile w = rt * y[i];
        acc_first[i] += w;
        for (int j = 0; j <= i; ++j) acc_second[Packed(i, j)] += w * y[j];
      }
    }
    *mass = acc_mass[0].sum();
    for (int i = 0; i < d; ++i) first[i] = acc_first[i].sum();
    for (int p = 0; p < packed; ++p) second[p] = acc_second[p].sum();
  }
};

using LogDensitiesKernel = void (*)(const double*, Eigen::Index, int, const double*,
                                    const double*, const double*, double, double*, Tile*);
using MomentsKernel = void (*)(const double*, Eigen::Index, int, const double*, const double*,
                               double*, double*, double*, Tile*);

template <int kD>
void SelectKernels(LogDensitiesKernel* log_densities, MomentsKernel* moments) {
  *log_densities = &Kernels<kD>::LogDensities;
  *moments = &Kernels<kD>::Moments;
}

// Parameters of one EM run and the factors its E-step needs.
struct Mixture {
  Eigen::VectorXd weights;                   // K
  Eigen::MatrixXd means;                     // D×K, one column per component
  std::vector<Eigen::MatrixXd> covariances;  // K of D×D, exactly symmetric
  std::vector<Eigen::MatrixXd> factors;      // lower Cholesky factors of covariances
  Eigen::MatrixXd inverse_pivots;            // D×K, 1 / L_ii
  Eigen::VectorXd log_norms;                 // K, log w_k − ½(D log 2π + log det Σ_k)
};

// State of one initialisation: paused after some iterations (racing) or finished.
struct RunOutcome {
  int restart = 0;
  Mixture mixture;
  Eigen::MatrixXd resp;  // responsibilities of the last E-step; kept only while paused
  bool converged = false;  // tol met (one more iteration follows, as in scikit-learn)
  bool finished = false;
  int iterations = 0;
  std::vector<double> trace;
};

// One EM fit from one k-means++ start. Holds every buffer, sized once, so the
// iterations allocate nothing and restarts reuse the memory.
//
// The working copy of the samples keeps the caller's N×D column-major layout
// (padded to whole tiles): each coordinate is a contiguous run over samples,
// so the kernels vectorise across samples. A D×N copy would put the short
// loop over D innermost, where 6 doubles fill only three SSE2 packets.
class EmRun {
 public:
  EmRun(const Eigen::MatrixXd& samples, const EmOptions& options)
      : x_(samples),
        options_(options),
        n_(samples.rows()),
        n_padded_((samples.rows() + kTile - 1) / kTile * kTile),
        d_(samples.cols()),
        k_(options.num_components),
        x_padded_(n_padded_, d_),
        resp_(n_padded_, k_),
        row_max_(n_padded_),
        row_sum_(n_padded_),
        sample_scratch_(n_),
        candidate_distances_(n_),
        closest_(n_),
        cumulative_(n_),
        labels_(static_cast<std::size_t>(n_)),
        nearest_(static_cast<std::size_t>(n_)),
        first_(d_),
        second_(Packed(static_cast<int>(d_), 0)),
        reference_(d_),
        llt_(d_) {
    // K^block < 2^1000, so a product of `block` sums in [1, K] stays finite.
    log_block_ = k_ == 1 ? n_ : std::max<Eigen::Index>(
                                    1, static_cast<Eigen::Index>(
                                           1000.0 / std::log2(static_cast<double>(k_))));
    block_products_.resize((n_ + log_block_ - 1) / log_block_);
    // Padding rows repeat the last sample (finite) and always get zero responsibility.
    x_padded_.topRows(n_) = samples;
    for (Eigen::Index n = n_; n < n_padded_; ++n) x_padded_.row(n) = samples.row(n_ - 1);
    switch (d_) {
      case 2: SelectKernels<2>(&log_densities_, &moments_); break;
      case 4: SelectKernels<4>(&log_densities_, &moments_); break;
      case 6: SelectKernels<6>(&log_densities_, &moments_); break;
      default:
        SelectKernels<0>(&log_densities_, &moments_);
        scratch_.resize(Kernels<0>::ScratchTiles(static_cast<int>(d_)));
        break;
    }
    // k-means runs on centred coordinates, optionally scaled to unit variance
    // per column (EmOptions::standardise_init).
    offset_ = samples.colwise().mean().transpose();
    scale_.setOnes(d_);
    if (options.standardise_init) {
      scale_ = ((samples.rowwise() - offset_.transpose()).colwise().squaredNorm().transpose() /
                static_cast<double>(n_))
                   .cwiseSqrt();
      for (Eigen::Index i = 0; i < d_; ++i) {
        if (!(scale_(i) > 0.0)) scale_(i) = 1.0;  // a constant column
      }
    }
    standardised_ = (samples.rowwise() - offset_.transpose()).array().rowwise() /
                    scale_.transpose().array();
    // Rounding-noise floor for Cholesky pivots, per coordinate.
    pivot_floor_ =
        (kNoiseFloor * x_.cwiseAbs().colwise().maxCoeff().transpose().array()).square().matrix();
    mixture_.weights.resize(k_);
    mixture_.means.resize(d_, k_);
    mixture_.covariances.assign(static_cast<std::size_t>(k_), Eigen::MatrixXd(d_, d_));
    mixture_.factors.assign(static_cast<std::size_t>(k_), Eigen::MatrixXd(d_, d_));
    mixture_.inverse_pivots.resize(d_, k_);
    mixture_.log_norms.resize(k_);
    mass_.resize(k_);
    log_weights_.resize(k_);
  }

  // k-means start of `restart`, then EM up to iteration `limit` (or convergence).
  RunOutcome Start(RandomEngine& rng, int restart, int limit) {
    restart_ = restart;
    RunOutcome outcome;
    outcome.restart = restart;

    // k-means++ seeds, Lloyd refinement, then the first M-step from hard labels.
    SeedCentres(rng);
    RefineCentres();
    resp_.setZero();
    for (Eigen::Index n = 0; n < n_; ++n) resp_(n, labels_[static_cast<std::size_t>(n)]) = 1.0;
    for (Eigen::Index k = 0; k < k_; ++k) {
      // A cluster left empty keeps its centre and gets reg_covar·I (what the
      // M-step yields for zero responsibility); see MStep.
      mixture_.covariances[static_cast<std::size_t>(k)].setZero();
      mixture_.covariances[static_cast<std::size_t>(k)].diagonal().setConstant(
          options_.reg_covar);
    }
    mixture_.means = (centres_.array().colwise() * scale_.array()).colwise() + offset_.array();
    MStep();
    Factorise(0);
    outcome.trace.push_back(EStep(0));
    Advance(outcome, limit);
    return outcome;
  }

  // Resumes a paused initialisation up to iteration `limit`. The mixture and
  // responsibilities are the whole state carried between iterations, so a
  // resumed run is bit-identical to an uninterrupted one.
  void Resume(RunOutcome& outcome, int limit) {
    if (outcome.finished) return;
    restart_ = outcome.restart;
    mixture_ = outcome.mixture;
    resp_ = outcome.resp;
    Advance(outcome, limit);
  }

 private:
  void Advance(RunOutcome& outcome, int limit) {
    // scikit-learn tests the change one iteration late, so the step that
    // meets tol is followed by one more; doing the same keeps the result at
    // least as good as scikit-learn's for the same start.
    while (!outcome.finished && outcome.iterations < limit) {
      const int iteration = outcome.iterations + 1;
      const double previous = outcome.trace.back();
      MStep();
      Factorise(iteration);
      const double current = EStep(iteration);
      outcome.trace.push_back(current);
      outcome.iterations = iteration;
      if (outcome.converged) {
        outcome.finished = true;
      } else {
        outcome.converged = std::abs(current - previous) < options_.tol;
        outcome.finished = iteration >= options_.max_iter;
      }
    }
    outcome.mixture = mixture_;
    if (outcome.finished) {
      outcome.resp.resize(0, 0);
    } else {
      outcome.resp = resp_;
    }
  }

  // Greedy k-means++ (Arthur & Vassilvitskii, with scikit-learn's
  // 2 + ⌊ln K⌋ candidates per centre): each new centre is drawn with
  // probability proportional to the squared distance to the nearest chosen
  // centre, keeping the candidate that lowers the total the most.
  void SeedCentres(RandomEngine& rng) {
    centres_.resize(d_, k_);
    const int trials = 2 + static_cast<int>(std::log(static_cast<double>(k_)));
    const auto first = static_cast<Eigen::Index>(UniformIndex(rng, static_cast<std::uint64_t>(n_)));
    centres_.col(0) = standardised_.row(first).transpose();
    SquaredDistances(centres_.col(0), closest_);
    double potential = closest_.sum();
    for (Eigen::Index c = 1; c < k_; ++c) {
      std::partial_sum(closest_.data(), closest_.data() + n_, cumulative_.data());
      double best_potential = std::numeric_limits<double>::infinity();
      Eigen::Index best = 0;
      for (int t = 0; t < trials; ++t) {
        Eigen::Index candidate;
        if (potential > 0.0) {
          const double u = UniformUnit(rng) * cumulative_(n_ - 1);
          candidate = std::upper_bound(cumulative_.data(), cumulative_.data() + n_, u) -
                      cumulative_.data();
          candidate = std::min(candidate, n_ - 1);
        } else {
          // Every sample coincides with a centre: any choice is as good.
          candidate =
              static_cast<Eigen::Index>(UniformIndex(rng, static_cast<std::uint64_t>(n_)));
        }
        SquaredDistances(standardised_.row(candidate).transpose(), candidate_distances_);
        const double candidate_potential = candidate_distances_.cwiseMin(closest_).sum();
        if (candidate_potential < best_potential) {
          best_potential = candidate_potential;
          best = candidate;
          sample_scratch_ = candidate_distances_;
        }
      }
      centres_.col(c) = standardised_.row(best).transpose();
      closest_ = closest_.cwiseMin(sample_scratch_);
      potential = closest_.sum();
    }
  }

  // Lloyd iterations until no label changes (scikit-learn runs k-means to
  // convergence too). An emptied cluster moves to the sample farthest from
  // its centre, as scikit-learn's k-means does, unless every sample sits on a
  // centre already (fewer distinct samples than K).
  void RefineCentres() {
    std::vector<Eigen::Index> counts(static_cast<std::size_t>(k_));
    std::fill(labels_.begin(), labels_.end(), Eigen::Index{-1});
    for (int iteration = 0; iteration < kMaxLloydIterations; ++iteration) {
      if (!AssignLabels()) return;

      std::fill(counts.begin(), counts.end(), 0);
      centres_.setZero();
      for (Eigen::Index n = 0; n < n_; ++n) {
        const Eigen::Index label = labels_[static_cast<std::size_t>(n)];
        centres_.col(label) += standardised_.row(n).transpose();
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
        centres_.col(old) -= standardised_.row(farthest).transpose();
        --counts[static_cast<std::size_t>(old)];
        labels_[static_cast<std::size_t>(farthest)] = k;
        counts[static_cast<std::size_t>(k)] = 1;
        centres_.col(k) = standardised_.row(farthest).transpose();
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
  bool AssignLabels() {
    closest_.setConstant(std::numeric_limits<double>::infinity());
    for (Eigen::Index k = 0; k < k_; ++k) {
      SquaredDistances(centres_.col(k), sample_scratch_);
      for (Eigen::Index n = 0; n < n_; ++n) {
        if (sample_scratch_(n) < closest_(n)) {
          closest_(n) = sample_scratch_(n);
          nearest_[static_cast<std::size_t>(n)] = k;
        }
      }
    }
    const bool changed = nearest_ != labels_;
    labels_ = nearest_;
    return changed;
  }

  // out(n) = ‖x_n − c‖².
  template <typename Centre>
  void SquaredDistances(const Centre& c, Eigen::VectorXd& out) const {
    out.setZero();
    for (Eigen::Index i = 0; i < d_; ++i) out.array() += (standardised_.col(i).array() - c(i)).square();
  }

  // Responsibilities into resp_ (overwriting the log densities in place);
  // returns the mean log-likelihood of the current mixture.
  double EStep(int iteration) {
    const int d = static_cast<int>(d_);
    for (Eigen::Index k = 0; k < k_; ++k) {
      log_densities_(x_padded_.data(), n_padded_, d, mixture_.means.col(k).data(),
                     mixture_.factors[static_cast<std::size_t>(k)].data(),
                     mixture_.inverse_pivots.col(k).data(), mixture_.log_norms(k),
                     resp_.col(k).data(), scratch_.data());
    }
    // Log-sum-exp over components, sample by sample, as whole-column passes:
    // branch-free loops keep many independent exp evaluations in flight.
    row_max_ = resp_.col(0);
    for (Eigen::Index k = 1; k < k_; ++k) row_max_ = row_max_.cwiseMax(resp_.col(k));
    row_sum_.setZero();
    for (Eigen::Index k = 0; k < k_; ++k) {
      // The clamp keeps ExpNonPositive in range (its result is 0 there anyway).
      resp_.col(k).array() = (resp_.col(k) - row_max_).array().max(kExpClamp);
      double* column = resp_.col(k).data();
      double* sum = row_sum_.data();
      for (Eigen::Index n = 0; n < n_padded_; ++n) {
        const double term = ExpNonPositive(column[n]);
        column[n] = term;
        sum[n] += term;
      }
    }
    // Σ_n log p(x_n) = Σ_n max_n + Σ_n log s_n with s_n = Σ_k exp(· − max_n)
    // in [1, K]. The second sum is taken as log Π s_n over blocks short
    // enough that the product cannot overflow: one log per block, not per sample.
    double total = row_max_.head(n_).sum();
    for (Eigen::Index start = 0; start < n_; start += log_block_) {
      block_products_(start / log_block_) =
          row_sum_.segment(start, std::min(log_block_, n_ - start)).prod();
    }
    total += block_products_.array().log().sum();
    row_sum_ = row_sum_.cwiseInverse();
    for (Eigen::Index k = 0; k < k_; ++k) resp_.col(k).array() *= row_sum_.array();
    for (Eigen::Index k = 0; k < k_; ++k) resp_.col(k).tail(n_padded_ - n_).setZero();
    if (!std::isfinite(total)) {
      std::ostringstream out;
      out << "FitGmm: the log-likelihood is not finite at EM iteration " << iteration
          << " of initialisation " << restart_
          << " (samples too far from every component for double precision); rescale the data, "
             "raise reg_covar (now "
          << options_.reg_covar << ") or lower K (now " << k_ << ")";
      throw NumericalError(out.str());
    }
    return total / static_cast<double>(n_);
  }

  // Weights, means and covariances from resp_. A component with no
  // responsibility mass at all (zero or subnormal) keeps its mean and
  // covariance: still a generalised EM step (the likelihood cannot drop),
  // unlike re-seeding, and it avoids scikit-learn's drift of such a mean to 0.
  void MStep() {
    const int d = static_cast<int>(d_);
    for (Eigen::Index k = 0; k < k_; ++k) {
      // Moments about the previous mean: one pass, and accurate because the
      // mean moves little (see the check below).
      reference_ = mixture_.means.col(k);
      double mass = 0.0;
      moments_(x_padded_.data(), n_padded_, d, resp_.col(k).data(), reference_.data(), &mass,
               first_.data(), second_.data(), scratch_.data());
      mass_(k) = mass;
      if (!(mass >= std::numeric_limits<double>::min())) continue;
      // Σ = second/mass − δδᵀ with δ = first/mass cancels badly once the mean
      // moved by more than a standard deviation in some coordinate; then
      // recentre on the new mean and accumulate again.
      bool recentre = false;
      for (int i = 0; i < d; ++i) {
        const double shift = first_(i) / mass;
        recentre = recentre || shift * shift > second_(Packed(i, i)) / mass - shift * shift;
      }
      if (recentre) {
        reference_ += first_ / mass;
        moments_(x_padded_.data(), n_padded_, d, resp_.col(k).data(), reference_.data(), &mass,
                 first_.data(), second_.data(), scratch_.data());
      }
      Eigen::MatrixXd& sigma = mixture_.covariances[static_cast<std::size_t>(k)];
      for (int i = 0; i < d; ++i) {
        const double shift_i = first_(i) / mass;
        mixture_.means(i, k) = reference_(i) + shift_i;
        for (int j = 0; j <= i; ++j) {
          const double value = second_(Packed(i, j)) / mass - shift_i * (first_(j) / mass);
          sigma(i, j) = value;
          sigma(j, i) = value;
        }
        sigma(i, i) += options_.reg_covar;
      }
    }
    const double total = (mass_.array() + kWeightFloorMass).sum();
    mixture_.weights = (mass_.array() + kWeightFloorMass) / total;
  }

  // Cholesky factors and log normalisers of every component.
  // @throws NumericalError when a covariance is not numerically positive definite.
  void Factorise(int iteration) {
    log_weights_ = mixture_.weights.array().log().matrix();
    for (Eigen::Index k = 0; k < k_; ++k) {
      const Eigen::MatrixXd& sigma = mixture_.covariances[static_cast<std::size_t>(k)];
      llt_.compute(sigma);
      Eigen::MatrixXd& factor = mixture_.factors[static_cast<std::size_t>(k)];
      factor = llt_.matrixLLT();
      bool ok = llt_.info() == Eigen::Success;
      for (Eigen::Index i = 0; ok && i < d_; ++i) {
        const double pivot = factor(i, i);
        ok = std::isfinite(pivot) && pivot * pivot > pivot_floor_(i);
      }
      if (!ok) FailCollapsed(k, iteration);
      // Eigen's vectorised log rather than std::log: the same bits on every
      // x86-64 machine, whatever libm variant the platform dispatches to.
      const auto pivots = factor.diagonal().array();
      mixture_.inverse_pivots.col(k) = pivots.inverse().matrix();
      const double log_det = 2.0 * pivots.log().sum();
      mixture_.log_norms(k) =
          log_weights_(k) - 0.5 * (static_cast<double>(d_) * kLogTwoPi + log_det);
    }
  }

  [[noreturn]] void FailCollapsed(Eigen::Index k, int iteration) const {
    std::ostringstream out;
    out.precision(6);
    out << "FitGmm: the covariance of component " << k
        << " is not positive definite after adding reg_covar = " << options_.reg_covar << " ("
        << (iteration == 0 ? std::string("right after the k-means initialisation")
                           : "at EM iteration " + std::to_string(iteration))
        << " of initialisation " << restart_ << "; the component holds " << mass_(k)
        << " samples' worth of responsibility): the data are degenerate for K = " << k_
        << " components (repeated or collinear samples). Raise reg_covar or lower K.";
    throw NumericalError(out.str());
  }

  const Eigen::MatrixXd& x_;
  const EmOptions& options_;
  const Eigen::Index n_;
  const Eigen::Index n_padded_;
  const Eigen::Index d_;
  const Eigen::Index k_;
  int restart_ = 0;

  LogDensitiesKernel log_densities_ = nullptr;
  MomentsKernel moments_ = nullptr;
  TileScratch scratch_;

  Mixture mixture_;
  Eigen::MatrixXd x_padded_;  // n_padded × D working copy
  Eigen::MatrixXd resp_;      // n_padded × K: log densities, then responsibilities
  Eigen::VectorXd row_max_;  // per sample: the largest log w_k N(x_n; k)
  Eigen::VectorXd row_sum_;  // per sample: Σ_k exp(·), then its inverse
  Eigen::Index log_block_;          // samples per product in EStep's log sum
  Eigen::VectorXd block_products_;  // one product of row sums per block
  Eigen::VectorXd mass_;         // K: Σ_n r_nk
  Eigen::VectorXd log_weights_;  // K
  Eigen::VectorXd pivot_floor_;
  // k-means state over the N real samples, in centred (and optionally scaled)
  // coordinates.
  Eigen::VectorXd offset_;        // column means
  Eigen::VectorXd scale_;         // 1, or the column standard deviations (1 if constant)
  Eigen::MatrixXd standardised_;  // N×D, (x − offset) / scale
  Eigen::MatrixXd centres_;       // D×K
  Eigen::VectorXd sample_scratch_;
  Eigen::VectorXd candidate_distances_;
  Eigen::VectorXd closest_;
  Eigen::VectorXd cumulative_;
  std::vector<Eigen::Index> labels_;
  std::vector<Eigen::Index> nearest_;
  // M-step moments of one component.
  Eigen::VectorXd first_;
  Eigen::VectorXd second_;
  Eigen::VectorXd reference_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
};

void CheckSamples(const Eigen::MatrixXd& samples, int state_dim, const EmOptions& options) {
  if (state_dim < 1) {
    throw InvalidArgument("FitGmm: state_dim must be >= 1, got " + std::to_string(state_dim));
  }
  if (samples.cols() != 2 * static_cast<Eigen::Index>(state_dim)) {
    throw InvalidArgument("FitGmm: samples have " + std::to_string(samples.cols()) +
                          " columns, expected 2 x state_dim = " + std::to_string(2 * state_dim));
  }
  if (samples.rows() < options.num_components) {
    throw InvalidArgument("FitGmm: " + std::to_string(samples.rows()) +
                          " samples cannot fit K = " + std::to_string(options.num_components) +
                          " components (need N >= K)");
  }
  for (Eigen::Index c = 0; c < samples.cols(); ++c) {
    for (Eigen::Index r = 0; r < samples.rows(); ++r) {
      if (!std::isfinite(samples(r, c))) {
        throw InvalidArgument("FitGmm: sample " + std::to_string(r) + ", column " +
                              std::to_string(c) + " is not finite");
      }
    }
  }
}

}  // namespace

EmResult FitGmm(const Eigen::MatrixXd& samples, int state_dim, const EmOptions& options,
                RandomEngine& rng) {
  std::string why;
  if (!options.IsValid(&why)) throw InvalidArgument("FitGmm: invalid EmOptions: " + why);
  CheckSamples(samples, state_dim, options);

  // One draw seeds every restart's own stream, so restart r's result depends
  // only on (engine state, r), never on the order restarts are run in.
  const std::uint64_t base_seed = rng();
  EmRun run(samples, options);
  std::vector<RunOutcome> runs;
  runs.reserve(static_cast<std::size_t>(options.n_init));
  // Racing pauses every restart even when all survive (same result, and it
  // keeps that path exercised); a single restart has nothing to race.
  const bool race = options.restart_selection == RestartSelection::kRace && options.n_init > 1;
  const int burn_in = race ? std::min(options.race_iterations, options.max_iter) : options.max_iter;
  for (int r = 0; r < options.n_init; ++r) {
    RandomEngine stream(DeriveSeed(base_seed, static_cast<std::uint64_t>(r)));
    runs.push_back(run.Start(stream, r, burn_in));
  }
  if (race) {
    // Rank by the log-likelihood after the burn-in; stable, so ties keep the
    // earlier restart. Only the leaders run on; a restart that already
    // finished during the burn-in competes with its final value anyway.
    std::vector<int> order(runs.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&runs](int a, int b) {
      return runs[static_cast<std::size_t>(a)].trace.back() >
             runs[static_cast<std::size_t>(b)].trace.back();
    });
    for (std::size_t rank = 0; rank < order.size(); ++rank) {
      RunOutcome& outcome = runs[static_cast<std::size_t>(order[rank])];
      if (rank < static_cast<std::size_t>(options.race_survivors)) {
        run.Resume(outcome, options.max_iter);
      } else if (!outcome.finished) {
        outcome.trace.clear();  // eliminated
      }
    }
  }
  int best_init = -1;
  for (int r = 0; r < options.n_init; ++r) {
    const RunOutcome& outcome = runs[static_cast<std::size_t>(r)];
    if (outcome.trace.empty()) continue;
    // Strictly better only: ties keep the earliest restart.
    if (best_init < 0 ||
        outcome.trace.back() > runs[static_cast<std::size_t>(best_init)].trace.back()) {
      best_init = r;
    }
  }
  RunOutcome& best = runs[static_cast<std::size_t>(best_init)];

  const Mixture& m = best.mixture;
  const int k_count = options.num_components;
  std::vector<Eigen::VectorXd> means;
  means.reserve(static_cast<std::size_t>(k_count));
  for (int k = 0; k < k_count; ++k) means.emplace_back(m.means.col(k));

  EmSummary summary;
  summary.converged = best.converged;
  summary.iterations = best.iterations;
  summary.mean_log_likelihood = best.trace.back();
  summary.best_init = best_init;
  const double n = static_cast<double>(samples.rows());
  const double d = static_cast<double>(samples.cols());
  const double p = k_count * d * (d + 1.0) / 2.0 + k_count * d + k_count - 1.0;
  summary.bic = -2.0 * n * summary.mean_log_likelihood + p * std::log(n);
  summary.aic = -2.0 * n * summary.mean_log_likelihood + 2.0 * p;
  summary.log_likelihood_trace = std::move(best.trace);

  return EmResult{Gmm(m.weights, std::move(means), m.covariances, state_dim),
                  std::move(summary)};
}

}  // namespace boptgmm
