# Report renderings: table, CSV, JSON and the SVG learning curve. nlohmann_json stays private.
add_library(boptgmm_adapter_report
  src/report_text.cc
  src/report_table_csv.cc
  src/report_json.cc
  src/learning_curve_svg.cc
)
add_library(boptgmm::adapter_report ALIAS boptgmm_adapter_report)
target_include_directories(boptgmm_adapter_report PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(boptgmm_adapter_report PUBLIC boptgmm::application PRIVATE nlohmann_json::nlohmann_json)
boptgmm_layer_options(boptgmm_adapter_report)
