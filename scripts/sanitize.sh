#!/usr/bin/env bash
# Builds bopt-gmm and its tests with AddressSanitizer + UndefinedBehaviorSanitizer
# (-DBOPTGMM_SANITIZE=ON) in a separate build directory and runs the whole ctest
# suite under them. Any sanitizer report fails: the instrumented code aborts the
# process at the first report (-fno-sanitize-recover=all, halt_on_error), so the
# test that caused it, or the integration test whose child it was, fails; the
# report is on that test's output (ctest --output-on-failure).
#   scripts/sanitize.sh                    configure, build and test into ./build-asan
#   BUILD_DIR=out scripts/sanitize.sh      build elsewhere
#   scripts/sanitize.sh -R 'test_domain'   extra arguments go to ctest
# Packages as for scripts/setup.sh (GCC ships the sanitizer runtimes).
# The allocation counter (tests/support/allocation_counter.cc) counts through
# ASan's allocation hooks in this build instead of replacing malloc.
set -euo pipefail

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build_dir=${BUILD_DIR:-$repo/build-asan}
jobs=$(nproc 2>/dev/null || echo 2)
export ASAN_OPTIONS="abort_on_error=1:detect_leaks=1:check_initialization_order=1:strict_init_order=1"
export UBSAN_OPTIONS="abort_on_error=1:halt_on_error=1:print_stacktrace=1"

# RelWithDebInfo: -O2 keeps the suite's run time bearable, -g names the lines.
# No -Werror: sanitizer instrumentation makes GCC warn falsely (e.g. -Wmaybe-uninitialized).
cmake -S "$repo" -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DBOPTGMM_SANITIZE=ON \
  ${CMAKE_ARGS:-}
cmake --build "$build_dir" -j "$jobs"

ctest --test-dir "$build_dir" --output-on-failure -j "$jobs" "$@"
echo "sanitize: no sanitizer reports; all tests passed"
