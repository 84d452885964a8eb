#pragma once
// Private to FitGmm: the inner loops of EM and k-means as function pointers,
// one table per instruction set, and the tile layout they share with their
// callers (em_run.cc, kmeans.cc).
//
// The kernels run over samples in tiles: kTile consecutive samples of one
// coordinate, held in a GCC/Clang vector of eight doubles. The working copy
// of the samples is padded to whole tiles.
//
// Every kernel exists three times, compiled from the same body
// (em_kernel_bodies.h): for baseline x86-64 (em_kernels_baseline.cc; a tile
// operation is four SSE2 instructions), and, chosen at run time when the CPU
// has them (EmOptions::kernels, em_cpu_dispatch.cc), for AVX2
// (em_kernels_avx2.cc; two) and AVX-512 (em_kernels_avx512.cc; one). All do
// the same IEEE operations in the same order on each lane, with no FMA (its
// single rounding would change results), and lane sums are reduced in one
// fixed order, so results are bit-identical whichever runs — and no -mavx2 /
// -march build flag is needed.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "boptgmm/domain/em.h"

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#define BOPTGMM_EM_HAS_AVX2_KERNELS 1
#else
#define BOPTGMM_EM_HAS_AVX2_KERNELS 0
#endif

namespace boptgmm::em_internal {

constexpr Eigen::Index kTile = 8;  // ExpNonPositiveTile permutes one tile of 8 powers
using Tile = double __attribute__((vector_size(kTile * sizeof(double))));

// ExpNonPositive's domain starts here; it returns 0 below about −707.7
// (where exp(x) < 2^−1021), so clamping arguments to it changes nothing.
constexpr double kExpClamp = -709.0;

// Index of entry (i, j), j <= i, in a row-wise packed lower triangle; the
// triangle of a d×d matrix has Packed(d, 0) entries.
constexpr int Packed(int i, int j) { return i * (i + 1) / 2 + j; }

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

// out[n] = log_norm − ½‖L⁻¹(x_n − μ)‖² for one component over all n samples
// of the column-major n×d `x` (n a multiple of kTile), with the lower
// Cholesky factor L (column-major d×d) and 1 / L_ii.
using LogDensitiesKernel = void (*)(const double* x, Eigen::Index n, int d, const double* mean,
                                    const double* factor, const double* inverse_pivots,
                                    double log_norm, double* out, Tile* scratch);
// Weighted moments about `reference` in one pass, with y_n = x_n − reference:
// *mass = Σ r_n, first = Σ r_n y_n (d), second = Σ r_n y_n y_nᵀ (packed lower).
using MomentsKernel = void (*)(const double* x, Eigen::Index n, int d, const double* r,
                               const double* reference, double* mass, double* first,
                               double* second, Tile* scratch);
// The E-step's log-sum-exp over K columns of n log densities, turning them
// into responsibilities (see LogSumExpBody).
using LogSumExpKernel = void (*)(double* resp, Eigen::Index n, Eigen::Index k_count,
                                 double* row_max, double* row_sum);
// k-means assignment: distance[n] = min_k ‖x_n − c_k‖², label[n] = the first
// k attaining it, for the column-major d×K `centres`.
using NearestCentresKernel = void (*)(const double* x, Eigen::Index n, Eigen::Index d,
                                      const double* centres, Eigen::Index k_count,
                                      double* distance, double* label);

// One compilation of every kernel for one joint dimension.
struct KernelTable {
  LogDensitiesKernel log_densities = nullptr;
  MomentsKernel moments = nullptr;
  LogSumExpKernel log_sum_exp = nullptr;
  NearestCentresKernel nearest_centres = nullptr;
  // Tiles of TileScratch the kernels need (0: none; only the general kernel
  // for a dimension without an unrolled one uses scratch).
  std::size_t scratch_tiles = 0;
};

// The widest compilation this CPU runs (a pure query of the processor, not
// of the environment; every choice gives the same bits).
enum class KernelIsa { kBaseline, kAvx2, kAvx512 };

// What `requested` means on this CPU (em_cpu_dispatch.cc).
KernelIsa ChooseKernelIsa(EmKernels requested);

// The kernels of `isa` for joint dimension d: unrolled for d = 2, 4, 6,
// general otherwise (em_cpu_dispatch.cc).
KernelTable SelectKernels(KernelIsa isa, int d);

// The tables of each compilation (em_kernels_<isa>.cc).
KernelTable BaselineKernels(int d);
#if BOPTGMM_EM_HAS_AVX2_KERNELS
KernelTable Avx2Kernels(int d);
KernelTable Avx512Kernels(int d);
#endif

}  // namespace boptgmm::em_internal
