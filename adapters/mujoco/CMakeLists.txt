# The MuJoCo simulation of the hatch, drawer and door tasks behind the
# Environment port, with scripted demonstrators. MuJoCo stays private.
find_package(mujoco 2.2 REQUIRED)
# The scene camera renders headless through EGL (Mesa's surfaceless platform).
find_package(OpenGL REQUIRED COMPONENTS EGL OpenGL)
add_library(boptgmm_adapter_mujoco
  src/mujoco_guard.cc
  src/task_parameters.cc
  src/mujoco_environment.cc
  src/scripted_demonstrator.cc
  src/episode_csv.cc
  src/scene_camera.cc
)
add_library(boptgmm::adapter_mujoco ALIAS boptgmm_adapter_mujoco)
target_include_directories(boptgmm_adapter_mujoco PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(boptgmm_adapter_mujoco PUBLIC boptgmm::application
                      PRIVATE boptgmm::infrastructure mujoco::mujoco OpenGL::EGL)
target_compile_definitions(boptgmm_adapter_mujoco PRIVATE
  BOPTGMM_MUJOCO_MODEL_DIR="${CMAKE_CURRENT_SOURCE_DIR}/models")
boptgmm_layer_options(boptgmm_adapter_mujoco)
