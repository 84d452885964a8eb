# Use-cases and the ports they drive. Speaks domain types only; no vendor headers.
add_library(boptgmm_application
  src/ports.cc
  src/run_ports.cc
  src/sensing_ports.cc
  src/sensor_agreement.cc
  src/optimize_settings.cc
  src/optimize_run.cc
  src/run_replay.cc
  src/episode_batch.cc
  src/run_driver.cc
  src/run_method.cc
  src/run_methods.cc
  src/method_bopt.cc
  src/method_online_gmm.cc
  src/fit_policy.cc
  src/episodes.cc
  src/inspect_policy.cc
  src/predict_velocities.cc
  src/report_runs.cc
)
add_library(boptgmm::application ALIAS boptgmm_application)
target_include_directories(boptgmm_application PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(boptgmm_application PUBLIC boptgmm::domain)
boptgmm_layer_options(boptgmm_application)
