// EM's inner loops for baseline x86-64 (SSE2: a tile is four 2-lane vectors),
// and for any other target GCC or Clang compiles (portable vector code).
#include "em_kernel_bodies.h"

#define BOPTGMM_EM_TARGET
#define BOPTGMM_EM_VECTOR Vector2
#define BOPTGMM_EM_TABLE BaselineKernels
#include "em_kernel_entry_points.inc"
