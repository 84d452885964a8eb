// Which compilation of EM's inner loops runs on this CPU.
#include "em_kernels.h"

namespace boptgmm::em_internal {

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

KernelTable SelectKernels(KernelIsa isa, int d) {
#if BOPTGMM_EM_HAS_AVX2_KERNELS
  if (isa == KernelIsa::kAvx2) return Avx2Kernels(d);
  if (isa == KernelIsa::kAvx512) return Avx512Kernels(d);
#else
  (void)isa;
#endif
  return BaselineKernels(d);
}

}  // namespace boptgmm::em_internal
