#include "boptgmm/domain/em.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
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
  if (acceleration != EmAcceleration::kNone && acceleration != EmAcceleration::kSquarem) {
    return fail("acceleration must be kNone or kSquarem, got " +
                std::to_string(static_cast<int>(acceleration)));
  }
  if (kernels != EmKernels::kAuto && kernels != EmKernels::kBaseline &&
      kernels != EmKernels::kAvx2) {
    return fail("kernels must be kAuto, kBaseline or kAvx2, got " +
                std::to_string(static_cast<int>(kernels)));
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
  if (extrapolations + extrapolations_rejected + step_cuts_covariance + step_cuts_weights > 0) {
    out << "  SQUAREM: " << extrapolations << " extrapolation(s) kept, " << extrapolations_rejected
        << " rejected (log-likelihood fell), steps shortened " << step_cuts_covariance
        << "x for covariances and " << step_cuts_weights << "x for weights\n";
  }
  out << "  distinct k-means starts: " << distinct_initialisations << "\n";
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

// SQUAREM: how often an extrapolated step that leaves the valid parameters
// is shortened (α ← (α − 1)/2, halfway towards the plain EM point) before
// EM goes on from the plain EM point instead.
constexpr int kMaxStepCuts = 3;
// SQUAREM: extrapolated candidates whose log-likelihood is computed per
// cycle; a candidate below the plain EM point is retried once with the step
// shortened the same way (each try costs an E-step).
constexpr int kMaxEvaluations = 2;
// SQUAREM: kept extrapolations that may be undone per run before it goes on
// as plain EM (bounds the work undos waste), and the relative fall of the
// log-likelihood that counts as one.
constexpr int kMaxUndone = 2;
constexpr double kUndoSlack = 1e-12;

// ExpNonPositive's domain starts here; it returns 0 below about −707.7
// (where exp(x) < 2^−1021), so clamping arguments to it changes nothing.
constexpr double kExpClamp = -709.0;



// The kernels run over samples in tiles: kTile consecutive samples of one
// coordinate, held in a GCC/Clang vector of eight doubles. The working copy
// of the samples is padded to whole tiles.
//
// Every kernel exists three times, compiled from the same body: for baseline
// x86-64 (a tile operation is four SSE2 instructions), and, chosen at run
// time when the CPU has them (EmOptions::kernels), for AVX2 (two) and
// AVX-512 (one). All do the same IEEE operations in the same order on each
// lane, with no FMA (its single rounding would change results), and lane
// sums are reduced in one fixed order, so results are bit-identical whichever
// runs — and no -mavx2 / -march build flag is needed.
constexpr Eigen::Index kTile = 8;  // ExpNonPositiveTile permutes one tile of 8 powers
// The helpers taking and returning tiles are always inlined, so GCC's note
// that a 64-byte vector changes the calling convention without AVX does not apply.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wpsabi"
#endif
using Tile = double __attribute__((vector_size(kTile * sizeof(double))));

// Heap tiles for the general kernel, aligned by hand to a whole tile:
// alignof(Tile) is 16 in baseline code, but the AVX2/AVX-512 compilations
// assume 32/64 and use aligned moves on it.
class TileScratch {
 public:
  TileScratch() = default;
  // The pointer points into the storage: copies would alias.
  TileScratch(const TileScratch&) = delete;
  TileScratch& operator=(const TileScratch&) = delete;

  void resize(std::size_t count) {
    storage_.assign((count + 1) * sizeof(Tile), std::byte{0});
    void* start = storage_.data();
    std::size_t space = storage_.size();
    tiles_ = static_cast<Tile*>(std::align(sizeof(Tile), count * sizeof(Tile), start, space));
  }
  Tile* data() { return tiles_; }

 private:
  std::vector<std::byte> storage_;
  Tile* tiles_ = nullptr;
};

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#define BOPTGMM_EM_HAS_AVX2_KERNELS 1
#define BOPTGMM_EM_INLINE inline __attribute__((always_inline))
// AVX-512F includes FMA, and GCC contracts a*b + c into one by default
// (-ffp-contract=fast): switched off here, or results would differ from the
// other compilations.
#define BOPTGMM_EM_AVX2 __attribute__((target("avx2"), optimize("fp-contract=off")))
#define BOPTGMM_EM_AVX512 __attribute__((target("avx512f"), optimize("fp-contract=off")))
#else
#define BOPTGMM_EM_HAS_AVX2_KERNELS 0
#define BOPTGMM_EM_INLINE inline
#endif

// Samples [start, start + kTile) of a column (unaligned load and store).
BOPTGMM_EM_INLINE Tile LoadTile(const double* column, Eigen::Index start) {
  Tile t;
  std::memcpy(&t, column + start, sizeof(Tile));
  return t;
}
BOPTGMM_EM_INLINE void StoreTile(const Tile& t, double* column, Eigen::Index start) {
  std::memcpy(column + start, &t, sizeof(Tile));
}
BOPTGMM_EM_INLINE Tile Broadcast(double value) {
  Tile t;
  for (int i = 0; i < kTile; ++i) t[i] = value;
  return t;
}
BOPTGMM_EM_INLINE double LaneSum(const Tile& t) {
  return ((t[0] + t[1]) + (t[2] + t[3])) + ((t[4] + t[5]) + (t[6] + t[7]));
}
template <int kCount = kTile>
BOPTGMM_EM_INLINE bool AllZero(const double* r) {
  bool zero = true;
  for (int i = 0; i < kCount; ++i) zero = zero && r[i] == 0.0;
  return zero;
}

// Machine vectors of 2, 4 and 8 doubles (SSE2, AVX2, AVX-512 registers).
using Vector2 = double __attribute__((vector_size(2 * sizeof(double))));
using Vector4 = double __attribute__((vector_size(4 * sizeof(double))));
using Vector8 = Tile;
template <typename V>
BOPTGMM_EM_INLINE V LoadAs(const double* p) {
  V v;
  std::memcpy(&v, p, sizeof(V));
  return v;
}
template <typename V>
BOPTGMM_EM_INLINE V BroadcastAs(double value) {
  V v;
  for (std::size_t i = 0; i < sizeof(V) / sizeof(double); ++i) v[i] = value;
  return v;
}

// Index of entry (i, j), j <= i, in a row-wise packed lower triangle; the
// triangle of a d×d matrix has Packed(d, 0) entries.
constexpr int Packed(int i, int j) { return i * (i + 1) / 2 + j; }

// Calls f(std::integral_constant<int, I>) for I = 0 .. N−1: straight-line
// code with constant indices, so small arrays of tiles become registers.
template <int N, typename F>
BOPTGMM_EM_INLINE void ForEach(F&& f) {
  [&]<int... I>(std::integer_sequence<int, I...>) {
    (f(std::integral_constant<int, I>{}), ...);
  }(std::make_integer_sequence<int, N>{});
}

// The inner loops of EM, one component at a time over all samples
// (column-major n×d data, n a multiple of kTile). kD > 0 is unrolled for that
// joint dimension (2, 4, 6 for |S| = 1, 2, 3); kD = 0 serves any d.
template <int kD>
struct KernelBodies {
  static constexpr int kPacked = Packed(kD, 0);

  // out[n] = log_norm − ½‖L⁻¹(x_n − μ)‖², the whitening done by forward
  // substitution with the lower Cholesky factor (column-major d×d).
  // Per sample, so any vector width V gives the same bits.
  template <typename V>
  static BOPTGMM_EM_INLINE void LogDensities(const double* x, Eigen::Index n, int /*d*/,
                                             const double* mean, const double* factor,
                                             const double* inverse_pivots, double log_norm,
                                             double* out, Tile* /*scratch*/) {
    std::array<V, kD> mean_t;
    std::array<V, kD> inverse_t;
    std::array<V, kPacked> factor_t;
    for (int i = 0; i < kD; ++i) {
      mean_t[i] = BroadcastAs<V>(mean[i]);
      inverse_t[i] = BroadcastAs<V>(inverse_pivots[i]);
      for (int j = 0; j < i; ++j) factor_t[Packed(i, j)] = BroadcastAs<V>(factor[i + j * kD]);
    }
    const V log_norm_t = BroadcastAs<V>(log_norm);
    const V half = BroadcastAs<V>(0.5);
    constexpr Eigen::Index kWidth = static_cast<Eigen::Index>(sizeof(V) / sizeof(double));
    for (Eigen::Index start = 0; start < n; start += kWidth) {
      std::array<V, kD> z;
      V norm = BroadcastAs<V>(0.0);
      ForEach<kD>([&](auto i_constant) {
        constexpr int i = decltype(i_constant)::value;
        V zi = LoadAs<V>(x + i * n + start) - mean_t[i];
        ForEach<i>([&](auto j_constant) {
          constexpr int j = decltype(j_constant)::value;
          zi -= factor_t[Packed(i, j)] * z[j];
        });
        zi *= inverse_t[i];
        norm += zi * zi;
        z[i] = zi;
      });
      const V result = log_norm_t - half * norm;
      std::memcpy(out + start, &result, sizeof(V));
    }
  }

  // Weighted moments about `reference` in one pass, with y_n = x_n − reference:
  // *mass = Σ r_n, first = Σ r_n y_n (d), second = Σ r_n y_n y_nᵀ (packed lower).
  // Lane l of every accumulator sums the samples n ≡ l (mod kTile) in order,
  // and the lanes are added by LaneSum. V is the machine vector used: one
  // pass for each V-wide slice of the tile's lanes, so narrower machines keep
  // their accumulators in registers (28 tiles would not fit) and give the
  // same bits.
  template <typename V>
  static BOPTGMM_EM_INLINE void Moments(const double* x, Eigen::Index n, int /*d*/,
                                        const double* r, const double* reference, double* mass,
                                        double* first, double* second, Tile* /*scratch*/) {
    constexpr int kWidth = static_cast<int>(sizeof(V) / sizeof(double));
    Tile lanes_mass;
    std::array<Tile, kD> lanes_first;
    std::array<Tile, kPacked> lanes_second;
    for (int slice = 0; slice < kTile; slice += kWidth) {
      std::array<V, kD> reference_t;
      for (int i = 0; i < kD; ++i) reference_t[i] = BroadcastAs<V>(reference[i]);
      V acc_mass = BroadcastAs<V>(0.0);
      std::array<V, kD> acc_first;
      std::array<V, kPacked> acc_second;
      for (V& a : acc_first) a = BroadcastAs<V>(0.0);
      for (V& a : acc_second) a = BroadcastAs<V>(0.0);
      for (Eigen::Index start = slice; start < n; start += kTile) {
        // Samples without responsibility add exact zeros: skip them.
        if (AllZero<kWidth>(r + start)) continue;
        const V rt = LoadAs<V>(r + start);
        acc_mass += rt;
        std::array<V, kD> y;
        ForEach<kD>([&](auto i_constant) {
          constexpr int i = decltype(i_constant)::value;
          y[i] = LoadAs<V>(x + i * n + start) - reference_t[i];
          const V w = rt * y[i];
          acc_first[i] += w;
          ForEach<i + 1>([&](auto j_constant) {
            constexpr int j = decltype(j_constant)::value;
            acc_second[Packed(i, j)] += w * y[j];
          });
        });
      }
      for (int l = 0; l < kWidth; ++l) {
        lanes_mass[slice + l] = acc_mass[l];
        for (int i = 0; i < kD; ++i) lanes_first[i][slice + l] = acc_first[i][l];
        for (int p = 0; p < kPacked; ++p) lanes_second[p][slice + l] = acc_second[p][l];
      }
    }
    *mass = LaneSum(lanes_mass);
    for (int i = 0; i < kD; ++i) first[i] = LaneSum(lanes_first[i]);
    for (int p = 0; p < kPacked; ++p) second[p] = LaneSum(lanes_second[p]);
  }
};

// Any dimension: the same arithmetic with runtime loops and tiles in a heap
// scratch buffer.
template <>
struct KernelBodies<0> {
  static std::size_t ScratchTiles(int d) {
    return static_cast<std::size_t>(1 + 2 * d + Packed(d, 0));
  }

  template <typename V>
  static BOPTGMM_EM_INLINE void LogDensities(const double* x, Eigen::Index n, int d,
                                             const double* mean, const double* factor,
                                             const double* inverse_pivots, double log_norm,
                                             double* out, Tile* scratch) {
    Tile* z = scratch;
    for (Eigen::Index start = 0; start < n; start += kTile) {
      Tile norm = Broadcast(0.0);
      for (int i = 0; i < d; ++i) {
        Tile zi = LoadTile(x + i * n, start) - Broadcast(mean[i]);
        for (int j = 0; j < i; ++j) zi -= Broadcast(factor[i + j * d]) * z[j];
        zi *= Broadcast(inverse_pivots[i]);
        norm += zi * zi;
        z[i] = zi;
      }
      StoreTile(Broadcast(log_norm) - Broadcast(0.5) * norm, out, start);
    }
  }

  // V is accepted for the same call syntax; this kernel always runs whole tiles.
  template <typename V>
  static BOPTGMM_EM_INLINE void Moments(const double* x, Eigen::Index n, int d, const double* r,
                                        const double* reference, double* mass, double* first,
                                        double* second, Tile* scratch) {
    const int packed = Packed(d, 0);
    Tile* acc_mass = scratch;
    Tile* acc_first = acc_mass + 1;
    Tile* acc_second = acc_first + d;
    Tile* y = acc_second + packed;
    for (int p = 0; p < 1 + d + packed; ++p) acc_mass[p] = Broadcast(0.0);
    for (Eigen::Index start = 0; start < n; start += kTile) {
      if (AllZero(r + start)) continue;
      const Tile rt = LoadTile(r, start);
      acc_mass[0] += rt;
      for (int i = 0; i < d; ++i) {
        y[i] = LoadTile(x + i * n, start) - Broadcast(reference[i]);
        const Tile w = rt * y[i];
        acc_first[i] += w;
        for (int j = 0; j <= i; ++j) acc_second[Packed(i, j)] += w * y[j];
      }
    }
    *mass = LaneSum(acc_mass[0]);
    for (int i = 0; i < d; ++i) first[i] = LaneSum(acc_first[i]);
    for (int p = 0; p < packed; ++p) second[p] = LaneSum(acc_second[p]);
  }
};

// exp(x) on every lane, for x in [kExpClamp, 0] (callers clamp), within 3 ulp
// (measured against glibc on 16 M arguments),
// and exactly 0 where the result would fall below 2^−1021.
//
// Why not Eigen's exp: it returns subnormals (~5e-309) instead of 0 far
// below −709, and subnormal operands slow the M-step down many times over
// (x86 handles them in microcode); exact zeros also let Moments() skip
// samples. And it is about half as fast as this: the exp of every
// sample–component pair dominates the E-step. Plain arithmetic and integer bit
// operations on vectors, with results that do not depend on the platform's libm.
// Integer vectors of the same shape, for ExpNonPositiveTile's bit operations.
template <typename V>
struct BitsFor;
template <>
struct BitsFor<Vector2> {
  using Type = std::uint64_t __attribute__((vector_size(2 * sizeof(double))));
};
template <>
struct BitsFor<Vector4> {
  using Type = std::uint64_t __attribute__((vector_size(4 * sizeof(double))));
};
template <>
struct BitsFor<Vector8> {
  using Type = std::uint64_t __attribute__((vector_size(8 * sizeof(double))));
};

template <typename V>
BOPTGMM_EM_INLINE V ExpNonPositiveTile(const V& x) {
  constexpr int kWidth = static_cast<int>(sizeof(V) / sizeof(double));
  using Bits = typename BitsFor<V>::Type;
  const auto Broadcast = [](double value) { return BroadcastAs<V>(value); };
  constexpr double kEightOverLn2 = 0x1.71547652b82fep+3;
  constexpr double kLn2Over8High = 0x1.62e42fee00000p-4;  // 33 bits: k·high is exact
  constexpr double kLn2Over8Low = 0x1.a39ef35793c76p-36;
  constexpr double kRoundShift = 0x1.8p52;  // adding it rounds to an integer
  // x = (8 m + j) ln2/8 + r with |r| <= ln2/16; the integer k = 8 m + j sits
  // in the low bits of `shifted`.
  const V shifted = x * Broadcast(kEightOverLn2) + Broadcast(kRoundShift);
  const V k = shifted - Broadcast(kRoundShift);
  const V r = (x - k * Broadcast(kLn2Over8High)) - k * Broadcast(kLn2Over8Low);
  // exp(r) by its Taylor series to r^8 (truncation < 2e-18 relative), in
  // Estrin's order: short dependency chains, so the exps of a tile overlap.
  const V r2 = r * r;
  const V r4 = r2 * r2;
  const V low = (Broadcast(1.0) + r) + r2 * (Broadcast(0.5) + r * Broadcast(1.0 / 6.0));
  const V high = (Broadcast(1.0 / 24.0) + r * Broadcast(1.0 / 120.0)) +
                    r2 * (Broadcast(1.0 / 720.0) + r * Broadcast(1.0 / 5040.0));
  const V p = low + r4 * (high + r4 * Broadcast(1.0 / 40320.0));
  // Offset k by 8·2048 so the word is non-negative (k >= −8 183 here), then
  // split it: j = k mod 8, m + 2048 = k div 8.
  const Bits word = std::bit_cast<Bits>(shifted) -
                        std::bit_cast<std::uint64_t>(kRoundShift) + std::uint64_t{8 * 2048};
  const Bits j = word & std::uint64_t{7};
  const Bits biased = (word >> 3) - std::uint64_t{2048 - 1021};  // m + 1021, wraps when m < −1021
  const Bits keep = (biased >> 63) - std::uint64_t{1};           // all ones when m >= −1021
  const V scale = std::bit_cast<V>((biased + std::uint64_t{2}) << 52);  // 2^m
  // 2^(j/8) for j = 0..7, correctly rounded (computed with 60-digit decimal
  // arithmetic): exactly one tile, so the lookup is a lane permutation.
  // With 8 lanes the table is one vector and the lookup a lane permutation.
  static constexpr double kPowers[8] = {
      0x1.0000000000000p+0, 0x1.172b83c7d517bp+0, 0x1.306fe0a31b715p+0, 0x1.4bfdad5362a27p+0,
      0x1.6a09e667f3bcdp+0, 0x1.8ace5422aa0dbp+0, 0x1.ae89f995ad3adp+0, 0x1.d5818dcfba487p+0};
  V table;
#if !defined(__clang__)
  if constexpr (kWidth == 8) {
    table = __builtin_shuffle(LoadAs<V>(kPowers), j);
  } else
#endif
  {
    for (int i = 0; i < kWidth; ++i) table[i] = kPowers[j[i]];
  }
  return std::bit_cast<V>(std::bit_cast<Bits>(p * table * scale) & keep);
}

// The log-sum-exp of the E-step in one pass over samples. `resp` holds K
// columns of n (a multiple of kTile) log densities l_nk. Per sample:
// row_max = max_k l_nk, e_nk = exp(max(l_nk − row_max, kExpClamp)) (the
// clamp keeps ExpNonPositive in range; its result is 0 there anyway),
// row_sum = Σ_k e_nk in order k = 0, 1, ..., and column k becomes
// e_nk · (1 / row_sum), the responsibilities.
template <typename V>
BOPTGMM_EM_INLINE void LogSumExpBody(double* resp, Eigen::Index n, Eigen::Index k_count,
                                     double* row_max, double* row_sum) {
  constexpr Eigen::Index kWidth = static_cast<Eigen::Index>(sizeof(V) / sizeof(double));
  const V clamp = BroadcastAs<V>(kExpClamp);
  for (Eigen::Index start = 0; start < n; start += kWidth) {
    V m = LoadAs<V>(resp + start);
    for (Eigen::Index k = 1; k < k_count; ++k) {
      const V l = LoadAs<V>(resp + k * n + start);
      m = m < l ? l : m;
    }
    V sum = BroadcastAs<V>(0.0);
    for (Eigen::Index k = 0; k < k_count; ++k) {
      V shifted = LoadAs<V>(resp + k * n + start) - m;
      shifted = shifted < clamp ? clamp : shifted;
      const V e = ExpNonPositiveTile(shifted);
      std::memcpy(resp + k * n + start, &e, sizeof(V));
      sum += e;
    }
    const V inverse = BroadcastAs<V>(1.0) / sum;
    for (Eigen::Index k = 0; k < k_count; ++k) {
      const V normalised = LoadAs<V>(resp + k * n + start) * inverse;
      std::memcpy(resp + k * n + start, &normalised, sizeof(V));
    }
    std::memcpy(row_max + start, &m, sizeof(V));
    std::memcpy(row_sum + start, &sum, sizeof(V));
  }
}

// k-means assignment over n (a multiple of kTile) samples of the
// column-major n×d `x`: distance[n] = min_k ‖x_n − c_k‖² (summed over
// coordinates in order) and label[n] = the first k attaining it, for the
// column-major d×K `centres`.
template <int kD, typename V>
BOPTGMM_EM_INLINE void NearestCentresBody(const double* x, Eigen::Index n, Eigen::Index d,
                                          const double* centres, Eigen::Index k_count,
                                          double* distance, double* label) {
  constexpr Eigen::Index kWidth = static_cast<Eigen::Index>(sizeof(V) / sizeof(double));
  if constexpr (kD > 0) {
    // Unrolled for D = kD: the tile's coordinates stay in registers for all
    // K centres; the same operations in the same order as the loop below.
    for (Eigen::Index start = 0; start < n; start += kWidth) {
      std::array<V, kD> xt;
      for (int i = 0; i < kD; ++i) xt[i] = LoadAs<V>(x + i * n + start);
      V best = BroadcastAs<V>(std::numeric_limits<double>::infinity());
      V best_k = BroadcastAs<V>(0.0);
      for (Eigen::Index k = 0; k < k_count; ++k) {
        V sum = BroadcastAs<V>(0.0);
        ForEach<kD>([&](auto i_constant) {
          constexpr int i = decltype(i_constant)::value;
          const V diff = xt[i] - BroadcastAs<V>(centres[i + k * kD]);
          sum += diff * diff;
        });
        const auto closer = sum < best;
        best = closer ? sum : best;
        best_k = closer ? BroadcastAs<V>(static_cast<double>(k)) : best_k;
      }
      std::memcpy(distance + start, &best, sizeof(V));
      std::memcpy(label + start, &best_k, sizeof(V));
    }
    return;
  }
  for (Eigen::Index start = 0; start < n; start += kWidth) {
    V best = BroadcastAs<V>(std::numeric_limits<double>::infinity());
    V best_k = BroadcastAs<V>(0.0);
    for (Eigen::Index k = 0; k < k_count; ++k) {
      V sum = BroadcastAs<V>(0.0);
      for (Eigen::Index i = 0; i < d; ++i) {
        const V diff = LoadAs<V>(x + i * n + start) - BroadcastAs<V>(centres[i + k * d]);
        sum += diff * diff;
      }
      const auto closer = sum < best;
      best = closer ? sum : best;
      best_k = closer ? BroadcastAs<V>(static_cast<double>(k)) : best_k;
    }
    std::memcpy(distance + start, &best, sizeof(V));
    std::memcpy(label + start, &best_k, sizeof(V));
  }
}

using LogDensitiesKernel = void (*)(const double*, Eigen::Index, int, const double*,
                                    const double*, const double*, double, double*, Tile*);
using MomentsKernel = void (*)(const double*, Eigen::Index, int, const double*, const double*,
                               double*, double*, double*, Tile*);
using LogSumExpKernel = void (*)(double*, Eigen::Index, Eigen::Index, double*, double*);
using NearestCentresKernel = void (*)(const double*, Eigen::Index, Eigen::Index, const double*,
                                      Eigen::Index, double*, double*);

// The two compilations of every body.
template <int kD>
struct Kernels {
  static void LogDensities(const double* x, Eigen::Index n, int d, const double* mean,
                           const double* factor, const double* inverse_pivots, double log_norm,
                           double* out, Tile* scratch) {
    KernelBodies<kD>::template LogDensities<Vector2>(x, n, d, mean, factor, inverse_pivots, log_norm, out, scratch);
  }
  static void Moments(const double* x, Eigen::Index n, int d, const double* r,
                      const double* reference, double* mass, double* first, double* second,
                      Tile* scratch) {
    KernelBodies<kD>::template Moments<Vector2>(x, n, d, r, reference, mass, first, second,
                                                scratch);
  }
#if BOPTGMM_EM_HAS_AVX2_KERNELS
  BOPTGMM_EM_AVX2 static void LogDensitiesAvx2(const double* x, Eigen::Index n, int d,
                                               const double* mean, const double* factor,
                                               const double* inverse_pivots, double log_norm,
                                               double* out, Tile* scratch) {
    KernelBodies<kD>::template LogDensities<Vector4>(x, n, d, mean, factor, inverse_pivots, log_norm, out, scratch);
  }
  BOPTGMM_EM_AVX2 static void MomentsAvx2(const double* x, Eigen::Index n, int d,
                                          const double* r, const double* reference,
                                          double* mass, double* first, double* second,
                                          Tile* scratch) {
    KernelBodies<kD>::template Moments<Vector4>(x, n, d, r, reference, mass, first, second,
                                                scratch);
  }
  BOPTGMM_EM_AVX512 static void LogDensitiesAvx512(const double* x, Eigen::Index n, int d,
                                               const double* mean, const double* factor,
                                               const double* inverse_pivots, double log_norm,
                                               double* out, Tile* scratch) {
    KernelBodies<kD>::template LogDensities<Vector8>(x, n, d, mean, factor, inverse_pivots, log_norm, out, scratch);
  }
  BOPTGMM_EM_AVX512 static void MomentsAvx512(const double* x, Eigen::Index n, int d,
                                          const double* r, const double* reference,
                                          double* mass, double* first, double* second,
                                          Tile* scratch) {
    KernelBodies<kD>::template Moments<Vector8>(x, n, d, r, reference, mass, first, second,
                                                scratch);
  }
#endif
};

template <int kD>
void NearestCentres(const double* x, Eigen::Index n, Eigen::Index d, const double* centres,
                    Eigen::Index k_count, double* distance, double* label) {
  NearestCentresBody<kD, Vector2>(x, n, d, centres, k_count, distance, label);
}
#if BOPTGMM_EM_HAS_AVX2_KERNELS
template <int kD>
BOPTGMM_EM_AVX2 void NearestCentresAvx2(const double* x, Eigen::Index n, Eigen::Index d,
                                        const double* centres, Eigen::Index k_count,
                                        double* distance, double* label) {
  NearestCentresBody<kD, Vector4>(x, n, d, centres, k_count, distance, label);
}
template <int kD>
BOPTGMM_EM_AVX512 void NearestCentresAvx512(const double* x, Eigen::Index n, Eigen::Index d,
                                            const double* centres, Eigen::Index k_count,
                                            double* distance, double* label) {
  NearestCentresBody<kD, Vector8>(x, n, d, centres, k_count, distance, label);
}
#endif

void LogSumExp(double* resp, Eigen::Index n, Eigen::Index k_count, double* row_max,
               double* row_sum) {
  LogSumExpBody<Vector2>(resp, n, k_count, row_max, row_sum);
}
#if BOPTGMM_EM_HAS_AVX2_KERNELS
BOPTGMM_EM_AVX2 void LogSumExpAvx2(double* resp, Eigen::Index n, Eigen::Index k_count,
                                   double* row_max, double* row_sum) {
  LogSumExpBody<Vector4>(resp, n, k_count, row_max, row_sum);
}
BOPTGMM_EM_AVX512 void LogSumExpAvx512(double* resp, Eigen::Index n, Eigen::Index k_count,
                                       double* row_max, double* row_sum) {
  LogSumExpBody<Vector8>(resp, n, k_count, row_max, row_sum);
}
#endif

// The widest compilation this CPU runs (a pure query of the processor, not
// of the environment; every choice gives the same bits).
enum class KernelIsa { kBaseline, kAvx2, kAvx512 };

KernelIsa ChooseKernelIsa(EmKernels requested) {
  if (requested == EmKernels::kBaseline) return KernelIsa::kBaseline;
#if BOPTGMM_EM_HAS_AVX2_KERNELS
  __builtin_cpu_init();
  if (requested == EmKernels::kAuto && __builtin_cpu_supports("avx512f")) {
    return KernelIsa::kAvx512;
  }
  if (__builtin_cpu_supports("avx2")) return KernelIsa::kAvx2;
#endif
  return KernelIsa::kBaseline;
}

template <int kD>
void SelectKernels(KernelIsa isa, LogDensitiesKernel* log_densities, MomentsKernel* moments,
                   LogSumExpKernel* log_sum_exp, NearestCentresKernel* nearest_centres) {
  *log_densities = &Kernels<kD>::LogDensities;
  *moments = &Kernels<kD>::Moments;
  *log_sum_exp = &LogSumExp;
  *nearest_centres = &NearestCentres<kD>;
#if BOPTGMM_EM_HAS_AVX2_KERNELS
  if (isa == KernelIsa::kAvx2) {
    *log_densities = &Kernels<kD>::LogDensitiesAvx2;
    *moments = &Kernels<kD>::MomentsAvx2;
    *log_sum_exp = &LogSumExpAvx2;
    *nearest_centres = &NearestCentresAvx2<kD>;
  } else if (isa == KernelIsa::kAvx512) {
    *log_densities = &Kernels<kD>::LogDensitiesAvx512;
    *moments = &Kernels<kD>::MomentsAvx512;
    *log_sum_exp = &LogSumExpAvx512;
    *nearest_centres = &NearestCentresAvx512<kD>;
  }
#else
  (void)isa;
#endif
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
  // SQUAREM cycle position (EM steps done since the cycle began: 0, 1, 2)
  // and the iterates it began with; kept only while paused.
  int phase = 0;
  int cycle_start_entry = 0;  // trace index of θ0
  Mixture cycle_start;
  Mixture cycle_middle;
  bool converged = false;  // tol met (one more iteration follows, as in scikit-learn)
  bool finished = false;
  int iterations = 0;
  int extrapolations = 0;
  int extrapolations_rejected = 0;
  int step_cuts_covariance = 0;
  int step_cuts_weights = 0;
  int undone = 0;             // kept extrapolations undone (see CheckLastExtrapolation)
  bool undo_pending = false;  // an extrapolation was kept and no EM step has followed yet
  Mixture undo_mixture;       // θ2 and its responsibilities while paused with undo_pending
  Eigen::MatrixXd undo_resp;
  std::vector<double> trace;  // empty: not run (a repeated start) or eliminated by racing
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
        resp_(n_padded_, k_),
        row_max_(n_padded_),
        row_sum_(n_padded_),
        candidate_centre_(d_),
        closest_(n_padded_),
        labels_(static_cast<std::size_t>(n_)),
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
    // When N is a whole number of tiles the caller's matrix is used as it is.
    if (n_padded_ == n_) {
      x_data_ = samples.data();
    } else {
      x_padded_.resize(n_padded_, d_);
      x_padded_.topRows(n_) = samples;
      for (Eigen::Index n = n_; n < n_padded_; ++n) x_padded_.row(n) = samples.row(n_ - 1);
      x_data_ = x_padded_.data();
    }
    // Only SQUAREM evaluates candidates into a second buffer.
    if (options.acceleration == EmAcceleration::kSquarem) resp_trial_.resize(n_padded_, k_);
    const KernelIsa isa = ChooseKernelIsa(options.kernels);
    switch (d_) {
      case 2: SelectKernels<2>(isa, &log_densities_, &moments_, &log_sum_exp_, &nearest_centres_); break;
      case 4: SelectKernels<4>(isa, &log_densities_, &moments_, &log_sum_exp_, &nearest_centres_); break;
      case 6: SelectKernels<6>(isa, &log_densities_, &moments_, &log_sum_exp_, &nearest_centres_); break;
      default:
        SelectKernels<0>(isa, &log_densities_, &moments_, &log_sum_exp_, &nearest_centres_);
        scratch_.resize(KernelBodies<0>::ScratchTiles(static_cast<int>(d_)));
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
    standardised_padded_.resize(n_padded_, d_);
    standardised_padded_.topRows(n_) = (samples.rowwise() - offset_.transpose()).array().rowwise() /
                                       scale_.transpose().array();
    for (Eigen::Index n = n_; n < n_padded_; ++n) {
      standardised_padded_.row(n) = standardised_padded_.row(n_ - 1);
    }
    assign_label_.resize(n_padded_);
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
    // SQUAREM measures steps in units of the data (column standard
    // deviations), so the step length does not depend on the units of s and ṡ.
    if (options.acceleration == EmAcceleration::kSquarem) {
      inverse_scale_ =
          ((samples.rowwise() - offset_.transpose()).colwise().squaredNorm().transpose() /
           static_cast<double>(n_))
              .cwiseSqrt();
      for (Eigen::Index i = 0; i < d_; ++i) {
        inverse_scale_(i) = inverse_scale_(i) > 0.0 ? 1.0 / inverse_scale_(i) : 1.0;
      }
      shifted_.resize(d_, d_);
    }
  }

  // k-means++ seeds and Lloyd refinement for one restart; the clusters are
  // then numbered by their lowest sample index (empty ones last), so equal
  // partitions give equal labels and centres whatever the seeding order.
  void Initialise(RandomEngine& rng) {
    SeedCentres(rng);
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

  // The k-means result of the last Initialise: the whole input of EM's start.
  const std::vector<Eigen::Index>& labels() const { return labels_; }
  const Eigen::MatrixXd& centres() const { return centres_; }

  // EM of `restart` from the last Initialise, up to iteration `limit` (or convergence).
  RunOutcome Start(int restart, int limit) {
    restart_ = restart;
    RunOutcome outcome;
    outcome.restart = restart;

    // The first M-step from the hard k-means labels.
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
    outcome.trace.push_back(EStep(0, /*strict=*/true));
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
    cycle_start_ = outcome.cycle_start;
    cycle_middle_ = outcome.cycle_middle;
    if (outcome.undo_pending) {
      saved_ = outcome.undo_mixture;
      resp_trial_ = outcome.undo_resp;
    }
    Advance(outcome, limit);
  }

 private:
  void Advance(RunOutcome& outcome, int limit) {
    const bool accelerate = options_.acceleration == EmAcceleration::kSquarem;
    while (!outcome.finished && outcome.iterations < limit) {
      // SQUAREM cycle: θ0 → EM → θ1 → EM → θ2, then try the extrapolation.
      // Until an extrapolation is kept the path is plain EM's, and so is the
      // tol test (per EM step). After one, the cycle is the accelerated
      // iteration and tol is tested on its whole change: an EM step right
      // after a long extrapolated step can change little although the fit is
      // still far from converged, and stopping there ended below plain EM.
      // Once tol is met only the one closing EM step remains.
      if (accelerate && outcome.undone < kMaxUndone && !outcome.converged) {
        if (outcome.phase == 2) {
          outcome.phase = 0;
          Extrapolate(outcome);
          const double cycle_start_value =
              outcome.trace[static_cast<std::size_t>(outcome.cycle_start_entry)];
          if (outcome.extrapolations > 0) {
            outcome.converged = outcome.trace.back() - cycle_start_value < options_.tol;
          }
          continue;
        }
        if (outcome.phase == 0) {
          cycle_start_ = mixture_;
          outcome.cycle_start_entry = static_cast<int>(outcome.trace.size()) - 1;
        } else {
          cycle_middle_ = mixture_;
        }
        ++outcome.phase;
        EmStep(outcome, /*test_tol=*/outcome.extrapolations == 0);
        CheckLastExtrapolation(outcome);
        continue;
      }
      EmStep(outcome, /*test_tol=*/true);
      CheckLastExtrapolation(outcome);
    }
    outcome.mixture = mixture_;
    if (outcome.finished) {
      outcome.resp.resize(0, 0);
      outcome.cycle_start = Mixture{};
      outcome.cycle_middle = Mixture{};
    } else {
      outcome.resp = resp_;
      outcome.cycle_start = cycle_start_;
      outcome.cycle_middle = cycle_middle_;
      if (outcome.undo_pending) {
        outcome.undo_mixture = saved_;
        outcome.undo_resp = resp_trial_;
      }
    }
  }

  // With reg_covar > 0 the log-likelihood is not what the regularised
  // M-step increases: an extrapolated point can score above the EM path and
  // the EM step from it then fall. If the EM step right after a kept
  // extrapolation lowers the log-likelihood, the extrapolation is undone
  // (back to the plain EM point θ2 it started from, whose state is still in
  // saved_ and resp_trial_) and EM goes on from there; after kMaxUndone
  // undos the run continues as plain EM. So no fall follows an extrapolation.
  void CheckLastExtrapolation(RunOutcome& outcome) {
    if (!outcome.undo_pending) return;
    outcome.undo_pending = false;
    const double before = outcome.trace[outcome.trace.size() - 2];
    if (outcome.trace.back() >= before - kUndoSlack * std::abs(before)) return;
    mixture_ = saved_;
    resp_.swap(resp_trial_);
    outcome.trace.resize(outcome.trace.size() - 2);
    outcome.iterations -= 2;
    --outcome.extrapolations;
    ++outcome.undone;
    outcome.converged = false;
    outcome.finished = false;
    outcome.phase = 0;
  }

  // One EM iteration from resp_. scikit-learn tests the change one iteration
  // late, so the step that meets tol is followed by one more; doing the same
  // keeps the result at least as good as scikit-learn's for the same start.
  // test_tol = false leaves the tol test to the caller (SQUAREM cycles).
  void EmStep(RunOutcome& outcome, bool test_tol) {
    const int iteration = outcome.iterations + 1;
    const double previous = outcome.trace.back();
    MStep();
    Factorise(iteration);
    const double current = EStep(iteration, /*strict=*/true);
    outcome.trace.push_back(current);
    outcome.iterations = iteration;
    if (outcome.converged) {
      outcome.finished = true;
    } else {
      if (test_tol) outcome.converged = std::abs(current - previous) < options_.tol;
      outcome.finished = iteration >= options_.max_iter;
    }
  }

  // SQUAREM's S3 step from θ0 = cycle_start_, θ1 = cycle_middle_ and the
  // current θ2 (whose E-step is in resp_): r = θ1 − θ0, v = θ2 − 2θ1 + θ0,
  // α = −‖r‖/‖v‖, θ' = θ0 − 2αr + α²v (α = −1 gives θ2). θ' is kept, as an
  // iteration, only if it is a valid mixture and its log-likelihood is at
  // least θ2's; otherwise θ2 and its responsibilities stay. Either way the
  // trace never falls.
  void Extrapolate(RunOutcome& outcome) {
    const Mixture& t0 = cycle_start_;
    const Mixture& t1 = cycle_middle_;
    const Mixture& t2 = mixture_;
    double rr = 0.0;
    double vv = 0.0;
    const auto add = [&rr, &vv](double a0, double a1, double a2, double scale) {
      const double r = (a1 - a0) * scale;
      const double v = (a2 - 2.0 * a1 + a0) * scale;
      rr += r * r;
      vv += v * v;
    };
    for (Eigen::Index k = 0; k < k_; ++k) {
      add(t0.weights(k), t1.weights(k), t2.weights(k), 1.0);
      const auto& c0 = t0.covariances[static_cast<std::size_t>(k)];
      const auto& c1 = t1.covariances[static_cast<std::size_t>(k)];
      const auto& c2 = t2.covariances[static_cast<std::size_t>(k)];
      for (Eigen::Index i = 0; i < d_; ++i) {
        add(t0.means(i, k), t1.means(i, k), t2.means(i, k), inverse_scale_(i));
        for (Eigen::Index j = 0; j <= i; ++j) {
          add(c0(i, j), c1(i, j), c2(i, j), inverse_scale_(i) * inverse_scale_(j));
        }
      }
    }
    if (!(vv > 0.0)) return;  // EM stood still or moved along a line: nothing to extrapolate
    double alpha = -std::sqrt(rr / vv);
    if (!(alpha < -1.0)) return;  // the step would not go beyond θ2

    saved_ = mixture_;
    int cuts = 0;
    int evaluations = 0;
    while (alpha < -1.0) {
      if (!BuildExtrapolation(alpha, outcome)) {
        if (++cuts > kMaxStepCuts) break;
        alpha = 0.5 * (alpha - 1.0);
        continue;
      }
      resp_.swap(resp_trial_);
      const double candidate = EStep(outcome.iterations + 1, /*strict=*/false);
      // NaN (a non-finite log-likelihood) fails the test too.
      if (candidate >= outcome.trace.back()) {
        outcome.trace.push_back(candidate);
        ++outcome.iterations;
        ++outcome.extrapolations;
        outcome.undo_pending = true;
        outcome.finished = outcome.iterations >= options_.max_iter;
        return;
      }
      resp_.swap(resp_trial_);
      ++outcome.extrapolations_rejected;
      if (++evaluations >= kMaxEvaluations) break;
      alpha = 0.5 * (alpha - 1.0);
    }
    mixture_ = saved_;
  }

  // θ' for step length α into mixture_ (θ2 is in saved_), factorised; false
  // (counting the reason) when a weight is not positive or some
  // Σ − reg_covar·I is not positive definite: EM never produces such a
  // mixture, and the next M-step would undo a covariance shrunk below the
  // regularisation, lowering the log-likelihood.
  bool BuildExtrapolation(double alpha, RunOutcome& outcome) {
    const Mixture& t0 = cycle_start_;
    const Mixture& t1 = cycle_middle_;
    const Mixture& t2 = saved_;
    const double c1 = -2.0 * alpha;
    const double c2 = alpha * alpha;
    const auto step = [c1, c2](double a0, double a1, double a2) {
      return a0 + c1 * (a1 - a0) + c2 * (a2 - 2.0 * a1 + a0);
    };
    double total = 0.0;
    for (Eigen::Index k = 0; k < k_; ++k) {
      const double w = step(t0.weights(k), t1.weights(k), t2.weights(k));
      if (!(w > 0.0)) {
        ++outcome.step_cuts_weights;
        return false;
      }
      mixture_.weights(k) = w;
      total += w;
    }
    mixture_.weights /= total;
    for (Eigen::Index k = 0; k < k_; ++k) {
      const auto& c0 = t0.covariances[static_cast<std::size_t>(k)];
      const auto& cm = t1.covariances[static_cast<std::size_t>(k)];
      const auto& ce = t2.covariances[static_cast<std::size_t>(k)];
      Eigen::MatrixXd& sigma = mixture_.covariances[static_cast<std::size_t>(k)];
      for (Eigen::Index i = 0; i < d_; ++i) {
        mixture_.means(i, k) = step(t0.means(i, k), t1.means(i, k), t2.means(i, k));
        for (Eigen::Index j = 0; j <= i; ++j) {
          const double value = step(c0(i, j), cm(i, j), ce(i, j));
          sigma(i, j) = value;
          sigma(j, i) = value;
        }
      }
      shifted_ = sigma;
      shifted_.diagonal().array() -= options_.reg_covar;
      llt_.compute(shifted_);
      bool ok = llt_.info() == Eigen::Success;
      for (Eigen::Index i = 0; ok && i < d_; ++i) ok = llt_.matrixLLT()(i, i) > 0.0;
      if (!ok) {
        ++outcome.step_cuts_covariance;
        return false;
      }
    }
    if (FactoriseAll() >= 0) {
      ++outcome.step_cuts_covariance;
      return false;
    }
    return true;
  }

  // Greedy k-means++ (Arthur & Vassilvitskii, with scikit-learn's
  // 2 + ⌊ln K⌋ candidates per centre): each new centre is drawn with
  // probability proportional to the squared distance to the nearest chosen
  // centre, keeping the candidate that lowers the total the most.
  //
  // Every buffer here is free outside k-means and rewritten before use, so
  // seeding borrows EM's: the running sums live in resp_, the candidates'
  // distances in the E-step's two per-sample vectors (fewer fresh pages per fit).
  void SeedCentres(RandomEngine& rng) {
    double* const cumulative = resp_.data();
    Eigen::VectorXd& best_distances = row_max_;
    Eigen::VectorXd& candidate_distances = row_sum_;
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
  void RefineCentres() {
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
  bool AssignLabels() {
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
  void SquaredDistances(const double* c, Eigen::VectorXd& out) const {
    auto head = out.head(n_).array();
    head.setZero();
    for (Eigen::Index i = 0; i < d_; ++i) {
      head += (standardised_padded_.col(i).head(n_).array() - c[i]).square();
    }
  }

  // Responsibilities into resp_ (overwriting the log densities in place);
  // returns the mean log-likelihood of the current mixture.
  // strict = false returns a non-finite value instead of throwing (for
  // extrapolated candidates, which are then rejected).
  double EStep(int iteration, bool strict) {
    const int d = static_cast<int>(d_);
    for (Eigen::Index k = 0; k < k_; ++k) {
      log_densities_(x_data_, n_padded_, d, mixture_.means.col(k).data(),
                     mixture_.factors[static_cast<std::size_t>(k)].data(),
                     mixture_.inverse_pivots.col(k).data(), mixture_.log_norms(k),
                     resp_.col(k).data(), scratch_.data());
    }
    // Log-sum-exp over components and the responsibilities, in one pass.
    log_sum_exp_(resp_.data(), n_padded_, k_, row_max_.data(), row_sum_.data());
    // Σ_n log p(x_n) = Σ_n max_n + Σ_n log s_n with s_n = Σ_k exp(· − max_n)
    // in [1, K]. The second sum is taken as log Π s_n over blocks short
    // enough that the product cannot overflow: one log per block, not per sample.
    double total = row_max_.head(n_).sum();
    for (Eigen::Index start = 0; start < n_; start += log_block_) {
      block_products_(start / log_block_) =
          row_sum_.segment(start, std::min(log_block_, n_ - start)).prod();
    }
    total += block_products_.array().log().sum();
    for (Eigen::Index k = 0; k < k_; ++k) resp_.col(k).tail(n_padded_ - n_).setZero();
    if (strict && !std::isfinite(total)) {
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
      moments_(x_data_, n_padded_, d, resp_.col(k).data(), reference_.data(), &mass,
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
        moments_(x_data_, n_padded_, d, resp_.col(k).data(), reference_.data(), &mass,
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
    const Eigen::Index failed = FactoriseAll();
    if (failed >= 0) FailCollapsed(failed, iteration);
  }

  // As Factorise; returns the first component whose covariance is not
  // numerically positive definite, or −1.
  Eigen::Index FactoriseAll() {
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
      if (!ok) return k;
      // Eigen's vectorised log rather than std::log: the same bits on every
      // x86-64 machine, whatever libm variant the platform dispatches to.
      const auto pivots = factor.diagonal().array();
      mixture_.inverse_pivots.col(k) = pivots.inverse().matrix();
      const double log_det = 2.0 * pivots.log().sum();
      mixture_.log_norms(k) =
          log_weights_(k) - 0.5 * (static_cast<double>(d_) * kLogTwoPi + log_det);
    }
    return -1;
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
  LogSumExpKernel log_sum_exp_ = nullptr;
  NearestCentresKernel nearest_centres_ = nullptr;
  TileScratch scratch_;

  Mixture mixture_;
  const double* x_data_ = nullptr;  // n_padded × D: the samples, or x_padded_
  Eigen::MatrixXd x_padded_;        // padded copy when N is not a whole number of tiles
  Eigen::MatrixXd resp_;      // n_padded × K: log densities, then responsibilities
  Eigen::MatrixXd resp_trial_;  // the other buffer, for an extrapolated candidate's E-step
  // SQUAREM: the cycle's first two iterates and the plain EM point, and the
  // per-coordinate inverse scales its step length is measured in.
  Mixture cycle_start_;
  Mixture cycle_middle_;
  Mixture saved_;
  Eigen::VectorXd inverse_scale_;
  Eigen::MatrixXd shifted_;  // Σ − reg_covar·I of a candidate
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
  Eigen::MatrixXd standardised_padded_;  // N×D (x − offset) / scale, padded to whole tiles
  Eigen::VectorXd assign_label_;
  Eigen::MatrixXd centres_;       // D×K
  Eigen::VectorXd candidate_centre_;  // D: a seeding candidate's coordinates
  // Squared distance of every padded sample to its nearest centre (sums use the first N).
  Eigen::VectorXd closest_;
  std::vector<Eigen::Index> labels_;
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
  // k-means partitions already run. EM from the same labels and centres is
  // the same computation, bit for bit, so a repeat can only tie and ties go
  // to the earlier restart: skipping it changes no result, only the time.
  std::vector<std::vector<Eigen::Index>> seen_labels;
  std::vector<Eigen::MatrixXd> seen_centres;
  int distinct = 0;
  for (int r = 0; r < options.n_init; ++r) {
    RandomEngine stream(DeriveSeed(base_seed, static_cast<std::uint64_t>(r)));
    run.Initialise(stream);
    bool repeated = false;
    for (std::size_t s = 0; s < seen_labels.size() && !repeated; ++s) {
      repeated = seen_labels[s] == run.labels() && seen_centres[s] == run.centres();
    }
    if (repeated) {
      RunOutcome skipped;
      skipped.restart = r;
      skipped.finished = true;
      runs.push_back(std::move(skipped));
      continue;
    }
    ++distinct;
    // Only a later restart can repeat this one.
    if (r + 1 < options.n_init) {
      seen_labels.push_back(run.labels());
      seen_centres.push_back(run.centres());
    }
    runs.push_back(run.Start(r, burn_in));
  }
  if (race) {
    // Rank by the log-likelihood after the burn-in; stable, so ties keep the
    // earlier restart. Only the leaders run on; a restart that already
    // finished during the burn-in competes with its final value anyway.
    std::vector<int> order;
    for (int r = 0; r < options.n_init; ++r) {
      if (!runs[static_cast<std::size_t>(r)].trace.empty()) order.push_back(r);
    }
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
  summary.extrapolations = best.extrapolations;
  summary.extrapolations_rejected = best.extrapolations_rejected;
  summary.step_cuts_covariance = best.step_cuts_covariance;
  summary.step_cuts_weights = best.step_cuts_weights;
  summary.distinct_initialisations = distinct;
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
