#!/usr/bin/env bash
# Times the rotating chain against its number of links (N = 2 ... 64) with spinvar_bench, fits
# the growth exponent of each curve (least squares of log t on log N) and draws a log-log PNG.
#   ./scripts/chain_scaling.sh [build] [out]
set -euo pipefail
build=${1:-build}
out=${2:-out}
mkdir -p "$out"
json="$out/chain_scaling.json"
"$build/spinvar_bench" --benchmark_filter='BM_Chain(FirstOrderPoint|MonteCarloSample)/[0-9]+$' \
  --benchmark_format=json >"$json"
dat="$out/chain_scaling.dat"
# name/N real_time(ms)
grep -E '"name"|"real_time"' "$json" | paste - - |
  sed -E 's/.*"name": "BM_Chain([A-Za-z]+)\/([0-9]+)".*"real_time": ([0-9.e+-]+).*/\1 \2 \3/' |
  grep -E '^[A-Za-z]+ [0-9]+ ' >"$dat"
for kind in FirstOrderPoint MonteCarloSample; do
  awk -v k="$kind" '$1 == k { x = log($2); y = log($3); n++; sx += x; sy += y; sxx += x * x; sxy += x * y }
    END { b = (n * sxy - sx * sy) / (n * sxx - sx * sx); printf "%s: t ~ N^%.2f (%d points)\n", k, b, n }' "$dat"
done | tee "$out/chain_scaling.txt"
gnuplot <<GP
set terminal pngcairo size 800,560
set output "$out/chain_scaling.png"
set logscale xy
set xlabel "links N"
set ylabel "time, ms"
set key left top
set grid
plot "< grep FirstOrderPoint $dat" using 2:3 with linespoints title "first-order point", \
     "< grep MonteCarloSample $dat" using 2:3 with linespoints title "Monte Carlo sample (21 speeds)"
GP
echo "wrote $out/chain_scaling.png"
