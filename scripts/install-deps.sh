#!/usr/bin/env bash
# Installs every Debian 12 package the Mnemo testbed builds, tests and benchmarks with.
# Idempotent: packages already present are skipped by apt. Runs as root (or through sudo).
set -euo pipefail

packages=(
  build-essential cmake ninja-build git pkg-config clang-format
  libeigen3-dev libceres-dev libnlopt-dev libnlopt-cxx-dev libboost-math1.74-dev
  libmujoco-dev libqhull-dev libbox2d-dev
  librapidcheck-dev libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev nlohmann-json3-dev libfmt-dev libspdlog-dev libyaml-cpp-dev
  python3 python3-dev python3-numpy python3-pot pybind11-dev
  librsvg2-bin  # rsvg-convert: tests render the experiment report's SVG figures to PNG
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "install-deps: installed ${missing[*]}"
