# BOPTGMM_SANITIZE=ON instruments every target of the project (libraries,
# bopt-gmm, the test suites, the benchmark) with AddressSanitizer and
# UndefinedBehaviorSanitizer. Any report aborts the process
# (-fno-sanitize-recover=all), so a test that triggers one fails.
# scripts/sanitize.sh builds and runs the suite this way (README.md,
# "Building by hand"). Prebuilt libraries (MuJoCo, SQLite, Boost) are not
# instrumented; ASan still checks their heap use through its malloc.

if(BOPTGMM_SANITIZE)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    message(FATAL_ERROR "BOPTGMM_SANITIZE needs GCC or Clang, not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  # Directory-wide, so it reaches every target defined after this include.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  # The allocation counter then counts through the sanitizer's hooks.
  add_compile_definitions(BOPTGMM_SANITIZE=1)
endif()
