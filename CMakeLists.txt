cmake_minimum_required(VERSION 3.22)
project(bopt-gmm VERSION 0.1.0 DESCRIPTION "Bayesian optimisation of GMM robot skills" LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# No -march=native: results must be bit-identical on every machine of the kind.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(BOPTGMM_BUILD_TESTS "Build the Catch2 test suite" ON)
option(BOPTGMM_BUILD_BENCHMARKS "Build the bopt-gmm-bench program" ON)
option(BOPTGMM_WERROR "Treat compiler warnings as errors" OFF)
option(BOPTGMM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer (scripts/sanitize.sh)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(BoptGmmTargets)
include(BoptGmmSanitize)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
find_package(nlohmann_json 3.10 REQUIRED)

add_subdirectory(domain)
# Support code for tests and benchmarks (the allocation counter).
add_subdirectory(tests/support)
add_subdirectory(application)
add_subdirectory(infrastructure)
add_subdirectory(adapters)
add_subdirectory(composition)

# Each layer may link only what its rules allow (docs/architecture.md).
boptgmm_check_links(boptgmm_domain ALLOWED Eigen3::Eigen Boost::headers Boost::boost)
boptgmm_check_links(boptgmm_application ALLOWED boptgmm::domain)
boptgmm_check_links(boptgmm_infrastructure ALLOWED Threads::Threads boptgmm::application)

if(BOPTGMM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
