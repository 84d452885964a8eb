#pragma once
// Private to the em_kernels_<isa>.cc files: the bodies of EM's and k-means'
// inner loops, templates over the machine vector V they run on (2, 4 or 8
// doubles). Each em_kernels_<isa>.cc instantiates them inside functions
// compiled for its instruction set (em_kernel_entry_points.inc).
//
// Everything here has internal linkage (an unnamed namespace) and is forced
// inline: each compilation must get its own copy, never one that the linker
// picked from another instruction set's file.

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <utility>

#include <Eigen/Core>

#include "em_kernels.h"

// The helpers taking and returning tiles are always inlined, so GCC's note
// that a 64-byte vector changes the calling convention without AVX does not apply.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wpsabi"
#endif

#if defined(__GNUC__)
#define BOPTGMM_EM_INLINE inline __attribute__((always_inline))
#else
#define BOPTGMM_EM_INLINE inline
#endif

namespace boptgmm::em_internal {
namespace {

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

}  // namespace
}  // namespace boptgmm::em_internal
