#!/usr/bin/env bash
# Installs every Debian package ibrflow needs to build, test and run.
# Idempotent: apt-get skips what is already installed. Debian 12 (bookworm).
set -euo pipefail

PACKAGES=(
  # toolchain
  g++ cmake ninja-build pkg-config git
  # libraries (see docs/ARCHITECTURE.md for who uses what)
  libeigen3-dev libopencv-dev libopencv-videoio-dev libopencv-contrib-dev libcgal-dev libopenmesh-dev
  libceres-dev libimgui-dev libglfw3-dev libtbb-dev nlohmann-json3-dev
  libassimp-dev libspdlog-dev libcli11-dev libegl-dev libgl1-mesa-dri libgl-dev
  libmaxflow-dev libstb-dev
  # SHA-256 of cached files at the CPU's speed (libcrypto)
  libssl-dev
  # the CNN car detector of ibr.detect.train (CPU libtorch)
  libtorch-dev
  # scene reconstruction from photos (CPU build), run by the ibr.scene.colmap node
  colmap
  # tests, benchmarks, fuzzing, headless windows
  libbenchmark-dev libgtest-dev libgmock-dev clang libclang-rt-14-dev xvfb xauth
  # the GPU benchmark kit (tools/gpu-kit.sh: jq reads the graph and plugin list;
  # tools/test-gpu-kit.sh runs it in a clean Debian root)
  jq debootstrap
  # the format check of .ci/run (tools/format.sh)
  clang-format
  # the SLURM engine's end-to-end test: a one-host cluster (tools/slurm-local.sh)
  slurmctld slurmd slurm-client munge
  # shared compile cache for developers working in several build folders (optional)
  ccache
)

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} packages present"
  exit 0
fi
echo "setup: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
