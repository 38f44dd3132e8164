#!/usr/bin/env bash
# ctest ngspice_s1_netlist: the S1 netlist of bench/ngspice_vs_exact.sh cannot rot.
# 1. It is generated from 'boostdesign export spice' (s1_netlist.py fails when the export's lines
#    it rewrites change) and its PWL sources equal the vin and iLoad boostdesign simulates in S1.
# 2. ngspice runs its first 2 ms (start-up from power-up, about 180 switching periods, < 2 s) and
#    switches as often as boostdesign's event-located and exact runs, in the whole 2 ms and in the last 20 %,
#    within 2 switch events (measured: -1 and 0; the start-up's first decision counts in boostdesign).
# Usage: check_s1_netlist.sh BOOSTDESIGN_EXE CONFIG.json WORK_DIR. Exit 77 (skip) without ngspice.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bd=$1
config=$2
work=$3
rm -rf "$work"
mkdir -p "$work"
name=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['name'])" "$config")

"$bd" export spice "$config" -o "$work/export" -q
python3 "$here/s1_netlist.py" "$config" "$work/export/$name.cir" "$work/s1.cir"
"$bd" simulate "$config" --scenario S1 --no-noise -o "$work/bd_s1" -q
python3 "$here/s1_compare.py" pwl --netlist "$work/s1.cir" --csv "$work/bd_s1/S1.csv"

if ! command -v ngspice >/dev/null; then
  echo "SKIP: ngspice not on PATH (Debian package ngspice, scripts/setup.sh)"
  exit 77
fi
python3 "$here/s1_netlist.py" "$config" "$work/export/$name.cir" "$work/s1_2ms.cir" --t-end 2e-3
(cd "$work" && ngspice -b s1_2ms.cir >ngspice.log 2>&1)
for engine in event-located exact; do
  "$bd" simulate "$config" --scenario S1 --engine "$engine" --no-noise --t-end 2e-3 -o "$work/bd_2ms_$engine" -q
  echo "boostdesign --engine $engine:"
  python3 "$here/s1_compare.py" check --ngspice "$work/s1_results.txt" --bd "$work/bd_2ms_$engine/S1_metrics.json" --tol 2
done
