# Catch2 test suites, one executable per area so a suite links only what it tests.
find_package(Catch2 2.13 REQUIRED)
include(Catch)

add_library(boptgmm_catch_main STATIC support/catch_main.cc)
target_link_libraries(boptgmm_catch_main PUBLIC Catch2::Catch2)
target_include_directories(boptgmm_catch_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

# boptgmm_add_test(<name> SOURCES <files>... LIBS <targets>...)
# Builds one suite and registers each TEST_CASE with ctest.
function(boptgmm_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE boptgmm_catch_main ${ARG_LIBS})
  target_compile_definitions(${name} PRIVATE
    BOPTGMM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    BOPTGMM_BINARY_DIR="${CMAKE_BINARY_DIR}")
  boptgmm_layer_options(${name})
  catch_discover_tests(${name} TEST_PREFIX "${name}: " PROPERTIES TIMEOUT 300)
endfunction()

add_subdirectory(architecture)
add_subdirectory(domain)
add_subdirectory(application)
add_subdirectory(infrastructure)
add_subdirectory(adapters)
add_subdirectory(composition)
add_subdirectory(integration)
