#!/usr/bin/env bash
# handfactory's set-up, for a fresh Debian 12 machine or a developer's checkout:
#
#   bash tools/setup.sh demo   install what is missing, build, render the demo shot to frames/
#   bash tools/setup.sh test   install what is missing, build, run the whole test suite (CTest),
#                              then again in an AddressSanitizer/UBSan build
#
# Both are idempotent: packages already installed and targets already built are not redone.
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
mode="${1:-}"
case "$mode" in
  demo|test) ;;
  *) echo "usage: bash tools/setup.sh demo|test" >&2; exit 2 ;;
esac

# Debian 12 packages: toolchain, the libraries we link, and the tools the tests run (Slurm and
# munge: the render farm test starts a one-node cluster of its own, tests/farm/slurm_test.sh).
# ffmpeg encodes `handfactory movie`'s MP4s (and its ffprobe checks them in the tests);
# fonts-dejavu-core is the font of the frame numbers on movies and contact sheets.
packages=(
  g++ cmake ninja-build pkg-config
  libembree-dev libopenimageio-dev openimageio-tools libopenexr-dev libimath-dev
  libtinygltf-dev nlohmann-json3-dev libtbb-dev libcli11-dev libssl-dev
  libqhull-dev
  libgtest-dev libbenchmark-dev
  slurm-wlm munge iproute2
  ffmpeg fonts-dejavu-core
)
# Node.js and npm run the Khronos glTF-Validator in the export tests (tools/gltf-validator). Only
# when there is no npm yet: a Node.js from elsewhere (NodeSource's) bundles its own and conflicts
# with Debian's npm package.
if [ "$mode" = test ] && ! command -v npm >/dev/null 2>&1; then packages+=(nodejs npm); fi
# Blender 3.4 (and the numpy its glTF importer needs) imports an exported shot in the export tests
# (ExportBlender.ImportsTheAnimatedHand, skipped where there is no Blender): about a minute of
# download, so the test run installs it and the demo does not.
if [ "$mode" = test ]; then packages+=(blender python3-numpy); fi
missing=()
for package in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" || missing+=("$package")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

jobs="$(nproc)"
configure_and_build() {  # build-dir, target ("" for all), extra cmake arguments...
  local dir="$1" target="$2"
  shift 2
  if [ ! -f "$dir/CMakeCache.txt" ]; then
    cmake -S . -B "$dir" -G Ninja "$@" >/dev/null
  fi
  cmake --build "$dir" --parallel "$jobs" ${target:+--target "$target"}
}

if [ "$mode" = demo ]; then
  # Only the program: the test suite and benchmarks are built by `setup.sh test`.
  configure_and_build build handfactory -DCMAKE_BUILD_TYPE=Release
  # Frames already on disk are kept, so a second run is instant; delete frames/ to render afresh.
  ./build/src/app/handfactory render scripts/demo.hf --skip-existing
  # The movie, unless it is newer than every frame.
  if [ ! -f frames/demo.mp4 ] || [ -n "$(find frames -maxdepth 1 -name 'demo.*.png' -newer frames/demo.mp4 -print -quit)" ]; then
    ./build/src/app/handfactory movie 'frames/demo.####.png' frames/demo.mp4
  fi
  echo "setup: the demo shot is in frames/ (demo.####.exr for compositing, demo.####.png to look at, demo.mp4 to play)"
  exit 0
fi

# The glTF-Validator at the version its package-lock.json pins (from the npm registry, once);
# HF_REQUIRE_GLTF_VALIDATOR makes the export tests fail rather than skip when it is missing.
if [ ! -d tools/gltf-validator/node_modules/gltf-validator ]; then
  (cd tools/gltf-validator && npm ci --no-audit --no-fund --loglevel=error)
fi
export HF_REQUIRE_GLTF_VALIDATOR=1
configure_and_build build "" -DCMAKE_BUILD_TYPE=Release
ctest --test-dir build --output-on-failure --parallel "$jobs"

# The same suite under AddressSanitizer and UndefinedBehaviorSanitizer (no benchmarks there),
# except the real-Slurm integration test (label farm): it drives a Slurm daemon for 45 s and more
# under the sanitizers, and runs the same handfactory code the other tests cover; once is enough.
# The same for the tests labelled `once` (GRASP's 36-grasp acceptance matrix: minutes in Release,
# far longer under the sanitizers; the other GRASP tests run there).
# -O1 -g1 (line tables, enough for the sanitizers' stack traces) compiles in half the time of
# RelWithDebInfo's -O2 -g, the larger part of CI's time on 2 cores.
configure_and_build build-asan "" -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" \
  -DHF_SANITIZE=ON -DHF_BUILD_BENCH=OFF
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure --parallel "$jobs" --label-exclude "farm|once"
