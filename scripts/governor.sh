#!/usr/bin/env bash
# Builds spinvar and runs the paper's governor studies (Figs. 10-14, Table 4) and the
# asymmetric study; results land in out/.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
# Ninja for a new build folder (it compiles a target's sources while the libraries it links are
# still being linked); an existing folder keeps the generator it was made with.
gen() { [ -f "$1/CMakeCache.txt" ] || echo "-G Ninja"; }
cmake -S . -B build $(gen build) -DCMAKE_BUILD_TYPE=Release >/dev/null
# Only what the run needs: the library, the command and the shipped plugins.
cmake --build build -j"$(nproc)" --target spinvar spinvar_plugin_governor
for s in spring damping mass length asymmetric; do
  ./build/spinvar run "studies/governor_$s.json" --out out "$@"
done
