# Test and benchmark support shared by several programs.

# Replaces the global allocation functions (operator new and glibc's malloc
# family) with counting versions. An OBJECT library, so the replacement is
# always linked in and never twice: link it into a program at most once.
add_library(boptgmm_allocation_counter OBJECT allocation_counter.cc)
target_include_directories(boptgmm_allocation_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
boptgmm_layer_options(boptgmm_allocation_counter)

# Header-only model builders shared by tests and benchmarks.
add_library(boptgmm_test_models INTERFACE)
target_include_directories(boptgmm_test_models INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(boptgmm_test_models INTERFACE boptgmm::domain)
