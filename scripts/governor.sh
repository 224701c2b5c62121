#!/usr/bin/env bash
# Builds spinvar and runs the paper's governor studies (Figs. 10-14, Table 4) and the
# asymmetric study; results land in out/.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
# Only what the run needs: the library, the command and the shipped plugins.
cmake --build build -j"$(nproc)" --target spinvar spinvar_plugin_governor
for s in spring damping mass length asymmetric; do
  ./build/spinvar run "studies/governor_$s.json" --out out "$@"
done
