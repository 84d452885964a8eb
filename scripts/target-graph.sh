#!/usr/bin/env bash
# Writes docs/targets.dot: the CMake target graph (cmake --graphviz) of the project's
# libraries and executables, without test suites. Needs the packages of scripts/setup.sh.
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
mkdir -p "$out/build"
# cmake reads graph options from CMakeGraphVizOptions.cmake in the build directory.
cat > "$out/build/CMakeGraphVizOptions.cmake" <<'OPTS'
set(GRAPHVIZ_IGNORE_TARGETS "^test_;^boptgmm_catch_main$;^Catch2::")
set(GRAPHVIZ_GENERATE_PER_TARGET FALSE)
set(GRAPHVIZ_GENERATE_DEPENDERS FALSE)
OPTS
cmake -S "$repo" -B "$out/build" -DCMAKE_BUILD_TYPE=Release --graphviz="$out/targets.dot" >/dev/null
cp "$out/targets.dot" "$repo/docs/targets.dot"
echo "wrote docs/targets.dot"
