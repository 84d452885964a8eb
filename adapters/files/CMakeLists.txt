# File formats: demo CSV, point/velocity CSV, policy JSON. nlohmann_json stays private.
add_library(boptgmm_adapter_files
  src/file_error.cc
  src/text_file.cc
  src/csv.cc
  src/demo_csv.cc
  src/point_csv.cc
  src/policy_json.cc
)
add_library(boptgmm::adapter_files ALIAS boptgmm_adapter_files)
target_include_directories(boptgmm_adapter_files PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(boptgmm_adapter_files PUBLIC boptgmm::application
                      PRIVATE boptgmm::infrastructure nlohmann_json::nlohmann_json)
boptgmm_layer_options(boptgmm_adapter_files)
