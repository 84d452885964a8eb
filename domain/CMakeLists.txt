# The domain: pure algorithms over Eigen and the standard library
# (header-only Boost maths/random allowed). No I/O of any kind.
add_library(boptgmm_domain
  src/random.cc
  src/bits.cc
  src/gmm.cc
  src/demonstration.cc
  src/em.cc
  src/em_run.cc
  src/kmeans.cc
  src/squarem.cc
  src/racing.cc
  src/em_cpu_dispatch.cc
  # One compilation of EM's inner loops per instruction set, from the same
  # bodies (em_kernel_bodies.h). The instruction set is chosen by function
  # attributes inside each file, not by per-file -m flags (see
  # em_kernels_avx2.cc), so these need no compile options of their own.
  src/em_kernels_baseline.cc
  src/em_kernels_avx2.cc
  src/em_kernels_avx512.cc
  src/gmr.cc
  src/stability.cc
  src/rollout.cc
  src/update_space.cc
  src/optimizer/sobol.cc
  src/optimizer/random_forest.cc
  src/optimizer/acquisition.cc
  src/optimizer/search_space.cc
  src/optimizer/trial_history.cc
  src/optimizer/acquisition_maximizer.cc
  src/optimizer/recommendation.cc
  src/optimizer/strategy.cc
  src/optimizer/smac_strategy.cc
  src/optimizer/random_strategy.cc
  src/optimizer/optimizer.cc
  src/optimizer/local_gp.cc
)
add_library(boptgmm::domain ALIAS boptgmm_domain)
target_include_directories(boptgmm_domain PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(boptgmm_domain PUBLIC Eigen3::Eigen Boost::headers)
boptgmm_layer_options(boptgmm_domain)
