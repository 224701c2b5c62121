#!/usr/bin/env bash
# Builds spinvar and runs the paper's double pendulum study; results land in out/.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)"
./build/spinvar run studies/double_pendulum_paper.json --out out "$@"
