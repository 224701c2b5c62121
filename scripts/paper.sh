#!/usr/bin/env bash
# Builds spinvar and runs the paper's double pendulum study; results land in out/.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
# Ninja for a new build folder (it compiles a target's sources while the libraries it links are
# still being linked); an existing folder keeps the generator it was made with.
gen() { [ -f "$1/CMakeCache.txt" ] || echo "-G Ninja"; }
cmake -S . -B build $(gen build) -DCMAKE_BUILD_TYPE=Release >/dev/null
# Only what the run needs: the library, the command and its plugin.
cmake --build build -j"$(nproc)" --target spinvar spinvar_plugin_double_pendulum
./build/spinvar run studies/double_pendulum_paper.json --out out "$@"
