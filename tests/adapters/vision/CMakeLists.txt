# Synthetic tag36h11 frames at known poses (and a writer of them as video), for the vision
# tests and for bopt-gmm-bench tags (which adds this folder itself when the tests are off).
find_package(BoptOpenCV 4.6 REQUIRED COMPONENTS core videoio)
add_library(boptgmm_synthetic_tags STATIC synthetic_tags.cc synthetic_video.cc)
target_include_directories(boptgmm_synthetic_tags PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(boptgmm_synthetic_tags PUBLIC boptgmm::adapter_vision PRIVATE BoptOpenCV::core BoptOpenCV::videoio)
boptgmm_layer_options(boptgmm_synthetic_tags)
