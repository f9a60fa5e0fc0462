#!/usr/bin/env bash
# Installs the Debian 12 packages myodem needs to build, test and plot.
# Runs apt-get only for what is missing (as root, or through sudo).
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libode-dev libeigen3-dev libboost-dev libboost-program-options-dev
  libxml2-dev libmuparser-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  gnuplot-nox python3
)
# extra packages, e.g. MYODEM_EXTRA_PACKAGES=lammps for the benchmarks
if [[ -n "${MYODEM_EXTRA_PACKAGES:-}" ]]; then
  read -r -a extra <<<"${MYODEM_EXTRA_PACKAGES}"
  packages+=("${extra[@]}")
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [[ ${#missing[@]} -eq 0 ]]; then
  echo "dependencies: all ${#packages[@]} packages are installed"
  exit 0
fi
echo "dependencies: installing ${missing[*]}"
if [[ $(id -u) -eq 0 ]]; then sudo=(); else sudo=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -qq
"${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
