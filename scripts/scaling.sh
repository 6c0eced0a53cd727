#!/usr/bin/env bash
# The scaling tables and plot of docs/performance.md ("Scaling"), from a checkout:
#   scripts/scaling.sh [all|cells|walkers|lyapunov|theory|plot]   (default: all)
# writes docs/scaling/{cells,walkers,lyapunov,theory}.csv and docs/scaling.svg, and appends
# the load average at the start and end of each sweep to docs/scaling/machine.txt.
#   cells     the hybrid's cost per step and per sample against M (20 .. 10^4), one thread
#   walkers   the same against walkers per cell (1 .. 10^4) at M = 100
#   lyapunov  one symmetric and one general Lyapunov solve per size on 1 and 2 threads
#   theory    `arsim theory` on configs/perf/theory-m2000.toml at M = 100 .. 4000 (the config
#             with grid.cells and method.interface = M/2 replaced), wall, user CPU and peak
#             memory by /usr/bin/time -v, beside the estimate of ar_theory::cost
#   plot      docs/scaling.svg from the CSV files (no measuring)
# About 4 minutes for cells and walkers, 2-4 for lyapunov and 1-2 for theory on an idle
# 2-core machine. Builds with the release profile first.
set -euo pipefail
cd "$(dirname "$0")/.."
what=${1:-all}
out=docs/scaling
mkdir -p "$out"
cargo build --release -q -p ar-benches --bin scaling --bin scaling_plot
cargo build --release -q -p ar-cli
bin=target/release

stamp() { echo "$(date -u +%FT%TZ) $1: $(cut -d' ' -f1-3 /proc/loadavg)" >> "$out/machine.txt"; }

run_sweep() {
  stamp "$1 start"
  "$bin/scaling" "$1" > "$out/$1.csv.tmp"
  mv "$out/$1.csv.tmp" "$out/$1.csv"
  stamp "$1 end"
}

theory_sweep() {
  stamp "theory start"
  local tmp
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' RETURN
  echo "cells,wall_s,user_s,peak_rss_bytes,estimate_bytes,estimate_flops,solver" > "$out/theory.csv.tmp"
  for m in 100 200 500 1000 2000 4000; do
    sed -e "s/^cells = .*/cells = $m/" -e "s/^interface = .*/interface = $((m / 2))/" \
      configs/perf/theory-m2000.toml > "$tmp/theory-m$m.toml"
    /usr/bin/time -v "$bin/arsim" theory "$tmp/theory-m$m.toml" --out "$tmp/out-$m" --force \
      > "$tmp/log-$m" 2> "$tmp/time-$m"
    local wall user rss solver est
    wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {n = split($2, p, ":"); s = 0; for (i = 1; i <= n; i++) s = s * 60 + p[i]; print s}' "$tmp/time-$m")
    user=$(awk -F': ' '/User time/ {print $2}' "$tmp/time-$m")
    rss=$(awk -F': ' '/Maximum resident set size/ {print $2 * 1024}' "$tmp/time-$m")
    solver=$(sed -n 's/.*(solver \([a-z-]*\),.*/\1/p' "$tmp/log-$m")
    est=$("$bin/scaling" estimate "$m")
    echo "$m,$wall,$user,$rss,$est,$solver" >> "$out/theory.csv.tmp"
  done
  mv "$out/theory.csv.tmp" "$out/theory.csv"
  stamp "theory end"
}

case $what in
  all) run_sweep cells; run_sweep walkers; run_sweep lyapunov; theory_sweep ;;
  cells|walkers|lyapunov) run_sweep "$what" ;;
  theory) theory_sweep ;;
  plot) ;;
  *) echo "usage: $0 [all|cells|walkers|lyapunov|theory|plot]" >&2; exit 2 ;;
esac
"$bin/scaling_plot" "$out" docs/scaling.svg
echo "written: $out/*.csv, docs/scaling.svg"
