# Suites of the integration layer.
boptgmm_add_test(test_integration_cli SOURCES test_cli.cc
  LIBS boptgmm::adapter_files boptgmm::domain nlohmann_json::nlohmann_json)
add_dependencies(test_integration_cli bopt-gmm)
boptgmm_add_test(test_integration_simulation SOURCES test_simulation_cli.cc
  LIBS nlohmann_json::nlohmann_json)
add_dependencies(test_integration_simulation bopt-gmm)
boptgmm_add_test(test_integration_optimize SOURCES test_optimize_cli.cc
  LIBS boptgmm::adapter_sqlite boptgmm::domain nlohmann_json::nlohmann_json)
add_dependencies(test_integration_optimize bopt-gmm)
boptgmm_add_test(test_integration_report SOURCES test_report_cli.cc
  LIBS boptgmm::adapter_sqlite boptgmm::application nlohmann_json::nlohmann_json)
add_dependencies(test_integration_report bopt-gmm)
boptgmm_add_test(test_integration_threads SOURCES test_threads_cli.cc LIBS boptgmm::infrastructure)
add_dependencies(test_integration_threads bopt-gmm)
# Robots over DDS: bopt-gmm against bopt-gmm-simbot processes and in-test
# peers on loopback (the raw-DDS peers use the adapter's entity layer).
find_package(SQLite3 REQUIRED)
boptgmm_add_test(test_integration_dds SOURCES test_dds_cli.cc
  LIBS boptgmm_dds_internal boptgmm::adapter_mujoco SQLite::SQLite3 nlohmann_json::nlohmann_json)
add_dependencies(test_integration_dds bopt-gmm bopt-gmm-simbot)
# Success sensing: evaluate and optimize judged by the AprilTag sensor on
# rendered frames, sense on drawn frames (OpenCV writes them), the tools' errors.
find_package(BoptOpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
boptgmm_add_test(test_integration_sensing SOURCES test_sensing_cli.cc
  LIBS boptgmm::adapter_vision SQLite::SQLite3 nlohmann_json::nlohmann_json
  BoptOpenCV::calib3d BoptOpenCV::imgcodecs BoptOpenCV::imgproc BoptOpenCV::core)
add_dependencies(test_integration_sensing bopt-gmm)
