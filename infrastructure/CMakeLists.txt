# Cross-cutting machinery: logging, thread pool, crash-safe file writes,
# signal handling, progress.
find_package(Threads REQUIRED)
add_library(boptgmm_infrastructure
  src/log.cc
  src/thread_pool.cc
  src/atomic_file.cc
)
add_library(boptgmm::infrastructure ALIAS boptgmm_infrastructure)
target_include_directories(boptgmm_infrastructure PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(boptgmm_infrastructure PUBLIC Threads::Threads)
boptgmm_layer_options(boptgmm_infrastructure)
# Run-time pieces of the optimise command: signals, clocks and console
# progress. They implement application ports, hence the link.
target_sources(boptgmm_infrastructure PRIVATE
  src/signals.cc
  src/clocks.cc
  src/progress.cc
  src/terminal_operator.cc
)
target_link_libraries(boptgmm_infrastructure PUBLIC boptgmm::application)
