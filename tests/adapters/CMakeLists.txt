# Suites of the adapters layer.
boptgmm_add_test(test_adapters_mujoco SOURCES test_mujoco.cc
  LIBS boptgmm::adapter_mujoco boptgmm::infrastructure boptgmm_allocation_counter)
boptgmm_add_test(test_adapters_files
  SOURCES test_demo_csv.cc test_point_csv.cc test_policy_json.cc test_synthetic.cc test_port_contracts.cc
  LIBS boptgmm::adapter_files boptgmm::adapter_synthetic nlohmann_json::nlohmann_json)
boptgmm_add_test(test_adapters_report SOURCES test_report_formats.cc LIBS boptgmm::adapter_report nlohmann_json::nlohmann_json)
# The SQLite trial store; the suite also opens raw connections to set up damaged files.
find_package(SQLite3 REQUIRED)
boptgmm_add_test(test_adapters_sqlite SOURCES test_sqlite_store.cc LIBS boptgmm::adapter_sqlite SQLite::SQLite3)
# The DDS robot protocol: entity layer and robot server against an in-test raw-DDS peer.
boptgmm_add_test(test_adapters_dds SOURCES test_dds_server.cc
  LIBS boptgmm::adapter_dds boptgmm_dds_internal boptgmm::adapter_mujoco boptgmm::infrastructure)
# The DDS robot protocol, optimiser side: the Environment over DDS against an
# in-test scripted robot (dds_test_robot.h).
boptgmm_add_test(test_adapters_dds_client SOURCES test_dds_environment.cc
  LIBS boptgmm::adapter_dds boptgmm_dds_internal boptgmm_allocation_counter)
# Some of its cases run bopt-gmm-simbot as a child process.
add_dependencies(test_adapters_dds bopt-gmm-simbot)
# The Environment contract against the Environment over DDS, served in-process
# by the robot side over a MuJoCo task.
boptgmm_add_test(test_adapters_dds_contract SOURCES test_dds_contract.cc
  LIBS boptgmm::adapter_dds boptgmm_dds_internal boptgmm::adapter_mujoco boptgmm::infrastructure
  boptgmm_allocation_counter)
# The vision adapter's I/O and sensors: camera sources,
# calibration files and chessboard calibration, the sensor config file, the
# live and scene AprilTag sensors, the monitor.
find_package(BoptOpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d)
boptgmm_add_test(test_adapters_vision_io SOURCES vision/test_vision_io.cc
  LIBS boptgmm::adapter_vision BoptOpenCV::calib3d BoptOpenCV::videoio BoptOpenCV::imgcodecs
  BoptOpenCV::imgproc BoptOpenCV::core)
# With the SuccessSensor contract run against the scene and the live sensor.
boptgmm_add_test(test_adapters_vision_sensor
  SOURCES vision/test_apriltag_sensor.cc vision/test_vision_contract.cc
  LIBS boptgmm_vision_internal boptgmm_allocation_counter BoptOpenCV::calib3d BoptOpenCV::videoio BoptOpenCV::imgcodecs
  BoptOpenCV::imgproc BoptOpenCV::core)
# The MuJoCo scene camera (EGL, headless); the suite reads the models'
# geometry with MuJoCo itself.
find_package(mujoco 2.2 REQUIRED)
boptgmm_add_test(test_adapters_scene_camera SOURCES test_scene_camera.cc
  LIBS boptgmm::adapter_mujoco boptgmm::infrastructure mujoco::mujoco)
# The AprilTag core: detection and pose on synthetic frames
# rendered at known poses (the renderer is shared with bopt-gmm-bench tags).
# bopt-gmm-bench may have added it already.
if(NOT TARGET boptgmm_synthetic_tags)
  add_subdirectory(vision)
endif()
boptgmm_add_test(test_adapters_vision_core SOURCES vision/test_tag_measurer.cc
  LIBS boptgmm_synthetic_tags boptgmm_vision_internal)
# Without an EGL vendor (glvnd finds no Mesa), the camera fails with a message
# naming the packages, instead of crashing or skipping.
add_test(NAME "test_adapters_scene_camera: without EGL the camera names the packages"
  COMMAND test_adapters_scene_camera --reporter compact "Cameras render on other threads*")
set_tests_properties("test_adapters_scene_camera: without EGL the camera names the packages" PROPERTIES
  ENVIRONMENT "__EGL_VENDOR_LIBRARY_FILENAMES=${CMAKE_CURRENT_BINARY_DIR}/no-such-vendor.json"
  PASS_REGULAR_EXPRESSION "scene camera: EGL lacks EGL_EXT_platform_base.*Debian packages libegl1, libegl-mesa0, libgl1-mesa-dri"
  TIMEOUT 60)
