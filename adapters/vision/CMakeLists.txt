# The AprilTag success sensor and the camera tooling behind the SuccessSensor
# port. AprilTag and the OpenCV modules stay PRIVATE.
find_package(apriltag 3.3 REQUIRED CONFIG)
find_package(BoptOpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d)
add_library(boptgmm_adapter_vision
  # detection, pose, measurement
  src/tag_measurer.cc
  src/tag_image.cc
  src/sensor_config_checks.cc
  # cameras, calibration, configuration, the sensors and the tooling
  src/camera_sources.cc
  src/calibration.cc
  src/sensor_config.cc
  src/apriltag_sensor.cc
  src/sensor_monitor.cc
)
add_library(boptgmm::adapter_vision ALIAS boptgmm_adapter_vision)
target_include_directories(boptgmm_adapter_vision PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(boptgmm_adapter_vision PUBLIC boptgmm::application
                      PRIVATE boptgmm::infrastructure apriltag::apriltag
                              BoptOpenCV::calib3d BoptOpenCV::videoio BoptOpenCV::imgcodecs
                              BoptOpenCV::imgproc BoptOpenCV::core nlohmann_json::nlohmann_json)
boptgmm_layer_options(boptgmm_adapter_vision)
# tests reach the per-frame core (src/tag_measurer.h) through this target.
add_library(boptgmm_vision_internal INTERFACE)
target_include_directories(boptgmm_vision_internal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(boptgmm_vision_internal INTERFACE boptgmm::adapter_vision)
