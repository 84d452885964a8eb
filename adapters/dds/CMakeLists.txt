# Robots over Cyclone DDS: the message types (generated from idl/ by idlc into
# the build tree), a small RAII layer over the C API shared by the robot and
# the optimiser side, and the robot-side server. Cyclone DDS stays private:
# no header under include/ sees dds/dds.h.
find_package(CycloneDDS 0.10 REQUIRED)
# idlc emits C (compound literals), so the generated sources compile as C.
enable_language(C)

# The generated types. Their headers are named after their ROS 2 package
# (geometry_msgs.h, ...) and reached only by the DDS targets below.
idlc_generate(TARGET boptgmm_dds_idl
  FILES idl/builtin_interfaces.idl idl/std_msgs.idl idl/geometry_msgs.idl idl/boptgmm_msgs.idl
  INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}/idl)
get_target_property(boptgmm_dds_generated boptgmm_dds_idl INTERFACE_SOURCES)

# The generated types as C, compiled with idlc's expectations (not the
# project's C++ warning flags).
add_library(boptgmm_dds_types STATIC ${boptgmm_dds_generated})
add_dependencies(boptgmm_dds_types boptgmm_dds_idl_generate)
target_include_directories(boptgmm_dds_types PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}>)
target_link_libraries(boptgmm_dds_types PUBLIC CycloneDDS::ddsc)

# Internal: the entity layer (src/dds_entities.h) over the generated types.
# Linked by boptgmm_adapter_dds and by the DDS tests (their raw-DDS peers);
# never by another layer.
add_library(boptgmm_dds_internal STATIC src/dds_entities.cc)
target_include_directories(boptgmm_dds_internal
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/src>
         $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(boptgmm_dds_internal PUBLIC boptgmm::domain boptgmm_dds_types CycloneDDS::ddsc)
boptgmm_layer_options(boptgmm_dds_internal)

# The adapter: the robot-side server (dds_robot_server.h).
add_library(boptgmm_adapter_dds
  src/dds_robot_server.cc
)
add_library(boptgmm::adapter_dds ALIAS boptgmm_adapter_dds)
target_include_directories(boptgmm_adapter_dds PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(boptgmm_adapter_dds PUBLIC boptgmm::application
                      PRIVATE boptgmm_dds_internal CycloneDDS::ddsc)
boptgmm_layer_options(boptgmm_adapter_dds)
