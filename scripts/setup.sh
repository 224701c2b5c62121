#!/usr/bin/env bash
# Installs spinvar's build and run dependencies from Debian's packages. Idempotent.
set -euo pipefail
pkgs=(cmake g++ make ninja-build libeigen3-dev libnlopt-cxx-dev libboost1.81-dev libboost-json1.81-dev
      libboost-program-options1.81-dev libboost-filesystem1.81-dev libtbb-dev catch2
      libbenchmark-dev gnuplot-nox libceres-dev)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; fi
$SUDO apt-get update
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends "${missing[@]}"
