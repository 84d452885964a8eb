// EM's inner loops for AVX2 (a tile is two 4-lane vectors), run only when
// the CPU has it (em_cpu_dispatch.cc).
//
// The instruction set is chosen per function by attribute, not by a -mavx2
// flag on this file: with the flag, any inline function of the standard
// library or Eigen that this file emits out of line could be the copy the
// linker keeps for the whole program, and would then run on CPUs without AVX2.
// GCC contracts a*b + c into an FMA by default (-ffp-contract=fast) where the
// target has one: switched off, or results would differ from the baseline's.
#include "em_kernel_bodies.h"

#if BOPTGMM_EM_HAS_AVX2_KERNELS
#define BOPTGMM_EM_TARGET __attribute__((target("avx2"), optimize("fp-contract=off")))
#define BOPTGMM_EM_VECTOR Vector4
#define BOPTGMM_EM_TABLE Avx2Kernels
#include "em_kernel_entry_points.inc"
#endif
