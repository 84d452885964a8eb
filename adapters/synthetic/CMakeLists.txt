# A synthetic demonstration source: converging reaching motions, for the
# first-run main job and for tests.
add_library(boptgmm_adapter_synthetic
  src/synthetic_demos.cc
)
add_library(boptgmm::adapter_synthetic ALIAS boptgmm_adapter_synthetic)
target_include_directories(boptgmm_adapter_synthetic PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(boptgmm_adapter_synthetic PUBLIC boptgmm::application)
boptgmm_layer_options(boptgmm_adapter_synthetic)
