# Synthetic tag36h11 frames at known poses, for the vision tests and for
# bopt-gmm-bench tags (which adds this folder itself when the tests are off).
add_library(boptgmm_synthetic_tags STATIC synthetic_tags.cc)
target_include_directories(boptgmm_synthetic_tags PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(boptgmm_synthetic_tags PUBLIC boptgmm::adapter_vision)
boptgmm_layer_options(boptgmm_synthetic_tags)
