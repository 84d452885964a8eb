# The bopt-gmm executable: flags and config files, and the wiring of adapters
# into use-cases. Boost.program_options stays private to this target.
add_executable(bopt-gmm
  src/main.cc
  src/cli.cc
  src/settings_flags.cc
  src/fit_command.cc
  src/predict_command.cc
  src/inspect_command.cc
  src/quickstart_command.cc
)
target_link_libraries(bopt-gmm PRIVATE
  boptgmm::application boptgmm::infrastructure
  boptgmm::adapter_files boptgmm::adapter_synthetic
  Boost::program_options)
target_compile_definitions(bopt-gmm PRIVATE BOPTGMM_VERSION="${PROJECT_VERSION}")
boptgmm_layer_options(bopt-gmm)

if(BOPTGMM_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
# The simulation commands (demos, evaluate) of the MuJoCo adapter.
target_sources(bopt-gmm PRIVATE src/command_demos.cc src/command_evaluate.cc)
target_link_libraries(bopt-gmm PRIVATE boptgmm::adapter_mujoco)
# The component graph that wires the main job (Boost.Graph, header-only),
# a library of its own so that its tests need not link the executable.
add_library(boptgmm_component_graph STATIC src/component_graph.cc)
add_library(boptgmm::component_graph ALIAS boptgmm_component_graph)
target_include_directories(boptgmm_component_graph PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/src>)
target_link_libraries(boptgmm_component_graph PUBLIC boptgmm::domain PRIVATE Boost::headers)
boptgmm_layer_options(boptgmm_component_graph)
# The main job: optimize, resume and graph (SQLite store, MuJoCo tasks).
target_sources(bopt-gmm PRIVATE src/optimize_command.cc src/optimize_plan.cc)
target_link_libraries(bopt-gmm PRIVATE boptgmm::adapter_sqlite boptgmm::component_graph)
# The runs and report commands: read-only over the SQLite store, rendered by the report adapter.
target_sources(bopt-gmm PRIVATE src/report_commands.cc)
target_link_libraries(bopt-gmm PRIVATE boptgmm::adapter_report boptgmm::adapter_sqlite)
# The robot choice (--robot mujoco|dds) of optimize, resume and evaluate:
# robots over Cyclone DDS through the DDS adapter.
target_sources(bopt-gmm PRIVATE src/robot_options.cc)
target_link_libraries(bopt-gmm PRIVATE boptgmm::adapter_dds)

# Success sensing: --sensor of optimize, resume and evaluate, and the camera
# tools sense and calibrate-camera (the vision adapter; rendered scenes from
# the MuJoCo adapter).
target_sources(bopt-gmm PRIVATE src/sensor_options.cc src/sensing_commands.cc)
target_link_libraries(bopt-gmm PRIVATE boptgmm::adapter_vision)

# The simulated robot: one MuJoCo task served over the DDS robot protocol.
add_executable(bopt-gmm-simbot src/simbot_main.cc)
target_link_libraries(bopt-gmm-simbot PRIVATE
  boptgmm::adapter_dds boptgmm::adapter_mujoco boptgmm::infrastructure Boost::program_options)
boptgmm_layer_options(bopt-gmm-simbot)
