// EM's inner loops for AVX-512F (a tile is one 8-lane vector), run only when
// the CPU has it (em_cpu_dispatch.cc). Attributes rather than a -mavx512f
// flag, and no FMA (AVX-512F includes it), for the reasons given in
// em_kernels_avx2.cc.
#include "em_kernel_bodies.h"

#if BOPTGMM_EM_HAS_AVX2_KERNELS
#define BOPTGMM_EM_TARGET __attribute__((target("avx512f"), optimize("fp-contract=off")))
#define BOPTGMM_EM_VECTOR Vector8
#define BOPTGMM_EM_TABLE Avx512Kernels
#include "em_kernel_entry_points.inc"
#endif
