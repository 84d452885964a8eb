#!/usr/bin/env bash
# Builds bopt-gmm and its tests with AddressSanitizer + UndefinedBehaviorSanitizer
# (-DBOPTGMM_SANITIZE=ON) in a separate build directory and runs the whole ctest
# suite under them. Any sanitizer report fails: the instrumented code aborts on
# the first report (-fno-sanitize-recover=all, abort_on_error=1), so the test
# that caused it fails, and every report is also written to
# $BUILD_DIR/sanitizer-reports/, which must stay empty; the script prints what
# it finds there (child processes of the integration tests included) and exits 1.
#   scripts/sanitize.sh                    configure, build and test into ./build-asan
#   BUILD_DIR=out scripts/sanitize.sh      build elsewhere
#   scripts/sanitize.sh -R 'test_domain'   extra arguments go to ctest
# Packages as for scripts/setup.sh (GCC ships the sanitizer runtimes).
set -euo pipefail

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build_dir=${BUILD_DIR:-$repo/build-asan}
jobs=$(nproc 2>/dev/null || echo 2)
reports=$build_dir/sanitizer-reports

rm -rf "$reports"
mkdir -p "$reports"
# log_path: one file per process that reports (<prefix>.<pid>), so nothing is
# lost in a child's redirected stderr. detect_leaks: LeakSanitizer at exit.
export ASAN_OPTIONS="abort_on_error=1:detect_leaks=1:check_initialization_order=1:strict_init_order=1:log_path=$reports/asan"
export UBSAN_OPTIONS="abort_on_error=1:halt_on_error=1:print_stacktrace=1:log_path=$reports/ubsan"

# RelWithDebInfo: -O2 keeps the suite's run time bearable, -g names the lines.
# No -Werror: sanitizer instrumentation makes GCC warn falsely (e.g. -Wmaybe-uninitialized).
cmake -S "$repo" -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DBOPTGMM_SANITIZE=ON \
  ${CMAKE_ARGS:-}
cmake --build "$build_dir" -j "$jobs"

status=0
ctest --test-dir "$build_dir" --output-on-failure -j "$jobs" "$@" || status=$?

shopt -s nullglob
found=("$reports"/*)
if ((${#found[@]})); then
  for report in "${found[@]}"; do
    echo "=== $report"
    cat "$report"
  done
  echo "sanitize: ${#found[@]} sanitizer report(s) in $reports" >&2
  status=1
fi
((status == 0)) && echo "sanitize: no sanitizer reports; all tests passed"
exit "$status"
