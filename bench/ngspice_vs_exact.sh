#!/usr/bin/env bash
# ngspice against boostdesign on the paper's scenario S1 (issue 12, "Against ngspice"), side by side
# on one machine, each timed as a whole process, and both against a reference solution.
#
# Usage: bench/ngspice_vs_exact.sh [BUILD_DIR (default build)]
# Environment:
#   CONFIG            config (default configs/paper.json)
#   BD_ENGINE_FLAGS   boostdesign simulate's engine flags (default "--engine exact"; when the binary
#                     refuses --engine the script says so and uses --event-located)
#   BD_REPEATS        boostdesign runs timed, the median is reported (default 5)
#   NGSPICE_TSTEP     the netlist's .tran TSTEP in s, no TMAX given (default 1e-6; ngspice's own
#                     step control, its maximum step then min(TSTEP, t_end/50))
#   NGSPICE_TOLERANCES  export (default): the export's .options (reltol=1e-6, abstol=1e-9,
#                     vntol=1e-6); ngspice: ngspice's default tolerances
#   WORK              folder for the netlists, results and logs (default a new temporary folder)
#
# It builds nothing: BUILD_DIR must hold boostdesign and bench/boostdesign_s1_reference (the
# default build). The ngspice run of the whole S1 takes minutes on a 2-core machine.
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:-build}" && pwd)
config=$(realpath "${CONFIG:-$root/configs/paper.json}")
engine=${BD_ENGINE_FLAGS:---engine exact}
repeats=${BD_REPEATS:-5}
tstep=${NGSPICE_TSTEP:-1e-6}
tolerances=${NGSPICE_TOLERANCES:-export}
work=${WORK:-$(mktemp -d "${TMPDIR:-/tmp}/ngspice_vs_exact.XXXXXX")}
mkdir -p "$work"
work=$(cd "$work" && pwd)

bd=$build/boostdesign
ref=$build/bench/boostdesign_s1_reference
for exe in "$bd" "$ref"; do
  [[ -x $exe ]] || { echo "ngspice_vs_exact: $exe not found: build the default targets first" >&2; exit 2; }
done
command -v ngspice >/dev/null || { echo "ngspice_vs_exact: ngspice not on PATH (Debian package ngspice, scripts/setup.sh)" >&2; exit 2; }

now() { date +%s.%N; }
elapsed() { python3 -c "import sys; print('%.6f' % (float(sys.argv[2]) - float(sys.argv[1])))" "$1" "$2"; }
# Runs a command as a whole process and prints "wall cpu" (s, cpu = user + system, bash's time).
timed() {
  local TIMEFORMAT='%R %U %S' w u s
  { time "$@" >/dev/null 2>"$work/timed_err.txt"; } 2>"$work/timed.txt" || { cat "$work/timed_err.txt" >&2; return 1; }
  read -r w u s <"$work/timed.txt"
  python3 -c "import sys; print(sys.argv[1], float(sys.argv[2]) + float(sys.argv[3]))" "$w" "$u" "$s"
}

echo "work folder: $work"
name=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['name'])" "$config")

# 1. The netlist: the export at the nominal point from power-up, with the S1 steps and the run.
"$bd" export spice "$config" -o "$work/export" -q
python3 "$root/bench/ngspice/s1_netlist.py" "$config" "$work/export/$name.cir" "$work/s1.cir" --tstep "$tstep" --tolerances "$tolerances"

# 2. boostdesign: one untimed run (it also tells whether the engine flags are known), then the timed ones.
# shellcheck disable=SC2086  # the engine flags are words
if ! "$bd" simulate "$config" --scenario S1 $engine --no-noise -o "$work/bd" -q 2>"$work/bd_err.txt"; then
  if grep -q -- "--engine" "$work/bd_err.txt"; then
    echo "boostdesign refuses '$engine' ($(head -1 "$work/bd_err.txt")): using --event-located at the config's Ts"
    engine=--event-located
    # shellcheck disable=SC2086
    "$bd" simulate "$config" --scenario S1 $engine --no-noise -o "$work/bd" -q
  else
    cat "$work/bd_err.txt" >&2
    exit 1
  fi
fi
bd_times=() bd_cpu=() synth_times=()
for _ in $(seq "$repeats"); do
  # shellcheck disable=SC2086
  read -r w c < <(timed "$bd" simulate "$config" --scenario S1 $engine --no-noise -o "$work/bd" -q)
  bd_times+=("$w")
  bd_cpu+=("$c")
done
# What the design costs of that: simulate synthesizes first (the h calibration included).
for _ in $(seq "$repeats"); do
  read -r w _ < <(timed "$bd" synth "$config" --no-validate -o "$work/synth" -q)
  synth_times+=("$w")
done

# 3. The reference: the same design, event-located at Ts = 5 ns.
t0=$(now)
"$ref" "$config" "$work/ref_metrics.json" 5e-9
t1=$(now)
ref_s=$(elapsed "$t0" "$t1")

# 4. ngspice, once (minutes), its default adaptive stepping.
echo "running ngspice -b s1.cir (minutes)..."
# bash's time: wall, user and system seconds of the whole process
TIMEFORMAT='%R %U %S'
{ time (cd "$work" && ngspice -b s1.cir >ngspice.log 2>&1); } 2>"$work/ngspice_time.txt"
read -r ng_s ng_user ng_sys <"$work/ngspice_time.txt"
printf 'ngspice_s %s (user %s, sys %s)\nboostdesign_s %s\nreference_s %s\nengine %s\n' "$ng_s" "$ng_user" "$ng_sys" \
  "${bd_times[*]}" "$ref_s" "$engine" >"$work/times.txt"
[[ -s $work/s1_results.txt ]] || { echo "ngspice wrote no results: see $work/ngspice.log" >&2; exit 1; }

echo
python3 "$root/bench/ngspice/s1_compare.py" report --config "$config" --ngspice "$work/s1_results.txt" \
  --ngspice-s "$ng_s" --ngspice-cpu-s "$(python3 -c "import sys; print(float(sys.argv[1]) + float(sys.argv[2]))" "$ng_user" "$ng_sys")" \
  --ref-s "$ref_s" --bd "$work/bd/S1_metrics.json" --bd-s "$(IFS=,; echo "${bd_times[*]}")" \
  --bd-cpu-s "$(IFS=,; echo "${bd_cpu[*]}")" --synth-s "$(IFS=,; echo "${synth_times[*]}")" \
  --ref "$work/ref_metrics.json" --engine="$engine" --tolerances "$tolerances"
