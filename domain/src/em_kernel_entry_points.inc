// Private to the em_kernels_<isa>.cc files, included once by each (no include
// guard on purpose): the out-of-line kernels of one compilation and its table.
// The including file defines
//   BOPTGMM_EM_TARGET  the function attributes that select the instruction set
//                      (empty for baseline x86-64),
//   BOPTGMM_EM_VECTOR  the machine vector the bodies run on (Vector2/4/8),
//   BOPTGMM_EM_TABLE   the name of the table function (declared in em_kernels.h),
// after including em_kernel_bodies.h.

namespace boptgmm::em_internal {
namespace {

template <int kD>
BOPTGMM_EM_TARGET void LogDensities(const double* x, Eigen::Index n, int d, const double* mean,
                                    const double* factor, const double* inverse_pivots,
                                    double log_norm, double* out, Tile* scratch) {
  KernelBodies<kD>::template LogDensities<BOPTGMM_EM_VECTOR>(x, n, d, mean, factor,
                                                             inverse_pivots, log_norm, out,
                                                             scratch);
}

template <int kD>
BOPTGMM_EM_TARGET void Moments(const double* x, Eigen::Index n, int d, const double* r,
                               const double* reference, double* mass, double* first,
                               double* second, Tile* scratch) {
  KernelBodies<kD>::template Moments<BOPTGMM_EM_VECTOR>(x, n, d, r, reference, mass, first,
                                                        second, scratch);
}

template <int kD>
BOPTGMM_EM_TARGET void NearestCentres(const double* x, Eigen::Index n, Eigen::Index d,
                                      const double* centres, Eigen::Index k_count,
                                      double* distance, double* label) {
  NearestCentresBody<kD, BOPTGMM_EM_VECTOR>(x, n, d, centres, k_count, distance, label);
}

BOPTGMM_EM_TARGET void LogSumExp(double* resp, Eigen::Index n, Eigen::Index k_count,
                                 double* row_max, double* row_sum) {
  LogSumExpBody<BOPTGMM_EM_VECTOR>(resp, n, k_count, row_max, row_sum);
}

template <int kD>
KernelTable TableFor(std::size_t scratch_tiles) {
  return KernelTable{.log_densities = &LogDensities<kD>,
                     .moments = &Moments<kD>,
                     .log_sum_exp = &LogSumExp,
                     .nearest_centres = &NearestCentres<kD>,
                     .scratch_tiles = scratch_tiles};
}

}  // namespace

KernelTable BOPTGMM_EM_TABLE(int d) {
  switch (d) {
    case 2: return TableFor<2>(0);
    case 4: return TableFor<4>(0);
    case 6: return TableFor<6>(0);
    default: return TableFor<0>(KernelBodies<0>::ScratchTiles(d));
  }
}

}  // namespace boptgmm::em_internal
