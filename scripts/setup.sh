#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine for bopt-gmm and builds the program in Release.
#   scripts/setup.sh            install packages, configure and build build/bin/bopt-gmm
#   BUILD_DIR=out scripts/setup.sh   build elsewhere
# Only bopt-gmm and the simulated robot bopt-gmm-simbot are built, so the first command of the README starts the
# main job without waiting for the test suites and benchmarks; scripts/test.sh
# builds those.
# Needs root or sudo for apt-get; safe to run again (it only installs what is missing).
set -euo pipefail

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build_dir=${BUILD_DIR:-$repo/build}

# Debian packages, by the layer that needs them (docs/architecture.md):
#   toolchain                 build-essential cmake
#   domain                    libeigen3-dev libboost-dev (header-only maths/random)
#   composition               libboost-program-options-dev libboost-graph-dev
#   adapters/files            nlohmann-json3-dev
#   adapters/mujoco           libmujoco-dev, plus libqhull-dev and libgl-dev, which
#                             mujoco's CMake config requires (qhull headers, OpenGL)
#   adapters/sqlite           libsqlite3-dev
#   adapters/dds              cyclonedds-dev, cyclonedds-tools (idlc generates the types)
#   adapters/vision           libapriltag-dev; only the OpenCV modules used (core,
#                             imgproc, imgcodecs, videoio, calib3d), not libopencv-dev
#   adapters/mujoco rendering libegl-dev, and Mesa's EGL and software renderer for
#                             headless frames: libegl1 libegl-mesa0 libgl1-mesa-dri
#   tests                     catch2
packages=(
  build-essential cmake
  libeigen3-dev libboost-dev
  libboost-program-options-dev libboost-graph-dev
  nlohmann-json3-dev
  libmujoco-dev libqhull-dev libgl-dev
  libsqlite3-dev
  cyclonedds-dev cyclonedds-tools
  libapriltag-dev
  libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev libopencv-videoio-dev
  libopencv-calib3d-dev
  libegl-dev libegl1 libegl-mesa0 libgl1-mesa-dri
  catch2
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  echo "setup: installing ${missing[*]}"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

jobs=$(nproc 2>/dev/null || echo 2)
cmake -S "$repo" -B "$build_dir" -DCMAKE_BUILD_TYPE=Release ${CMAKE_ARGS:-}
cmake --build "$build_dir" -j "$jobs" --target bopt-gmm bopt-gmm-simbot
echo "setup: built $build_dir/bin/bopt-gmm and bopt-gmm-simbot (scripts/test.sh builds the tests and benchmarks)"
