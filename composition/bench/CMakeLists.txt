# bopt-gmm-bench: benchmark programs (not tests). Figures go to docs/performance.md.
add_executable(bopt-gmm-bench
  bench_main.cc
  bench_gmr.cc
  bench_em.cc
  bench_optimizer.cc
  test_functions.cc
  bench_surrogate.cc
  bench_simulation.cc
  bench_calibrate.cc
  bench_render.cc
)
# The allocation counter proves the timed GMR loops allocate nothing.
target_link_libraries(bopt-gmm-bench PRIVATE boptgmm::domain boptgmm_allocation_counter boptgmm_test_models)
boptgmm_layer_options(bopt-gmm-bench)
target_link_libraries(bopt-gmm-bench PRIVATE boptgmm::adapter_mujoco boptgmm::infrastructure)
target_sources(bopt-gmm-bench PRIVATE bench_trial_store.cc)
target_link_libraries(bopt-gmm-bench PRIVATE boptgmm::adapter_sqlite)
# The DDS control loop against bopt-gmm-simbot (started from the same directory).
target_sources(bopt-gmm-bench PRIVATE bench_dds.cc)
target_link_libraries(bopt-gmm-bench PRIVATE boptgmm::adapter_dds)
add_dependencies(bopt-gmm-bench bopt-gmm-simbot)
# AprilTag detection and pose: time per frame, frames/s on 2 threads, and
# accuracy on synthetic frames (the renderer lives with the vision tests).
if(NOT TARGET boptgmm_synthetic_tags)
  add_subdirectory(${PROJECT_SOURCE_DIR}/tests/adapters/vision ${CMAKE_BINARY_DIR}/synthetic_tags)
endif()
target_sources(bopt-gmm-bench PRIVATE bench_tags.cc)
target_link_libraries(bopt-gmm-bench PRIVATE boptgmm::adapter_vision boptgmm_vision_internal boptgmm_synthetic_tags)
