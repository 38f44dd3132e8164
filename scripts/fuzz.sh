#!/usr/bin/env bash
# Builds the libFuzzer targets (preset `fuzz`, clang, ASan + UBSan) and runs each over its seed
# corpus for SECONDS (default 60). Usage: scripts/fuzz.sh [seconds] [target...]
# Targets: config sweep irradiance merge units. New inputs found go to build-fuzz/corpus/<target>
# (the committed seeds in tests/fuzz/corpus/ stay as they are); a crash stops the run with the
# reproducer in build-fuzz/artifacts/<target>/ and a non-zero exit. Prints executions per target.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-60}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(config sweep irradiance merge units)

cmake --preset fuzz -S "$here" >/dev/null
cmake --build "$here/build-fuzz" -j"$(nproc)" --target boostdesign_fuzzers

# Leaks are findings too; an input above 2 GB RSS or FUZZ_TIMEOUT s (default 10) is one
# (unbounded work). On a loaded machine a starved process can pass 10 s: raise FUZZ_TIMEOUT.
export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:${UBSAN_OPTIONS:-}"
status=0
for t in "${targets[@]}"; do
  work="$here/build-fuzz/corpus/$t"
  artifacts="$here/build-fuzz/artifacts/$t"
  mkdir -p "$work" "$artifacts"
  log="$here/build-fuzz/fuzz_$t.log"
  # -max_len: the inputs are text files; 64 KB leaves room for deep nesting and long lines.
  if "$here/build-fuzz/tests/fuzz/fuzz_$t" "$work" "$here/tests/fuzz/corpus/$t" \
      -max_total_time="$seconds" -max_len=65536 -timeout="${FUZZ_TIMEOUT:-10}" -rss_limit_mb=2048 \
      -artifact_prefix="$artifacts/" -print_final_stats=1 >"$log" 2>&1; then
    result=ok
  else
    result=CRASH
    status=1
  fi
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  echo "fuzz_$t: ${execs:-?} executions in ${seconds} s: $result (log $log)"
  [ "$result" = ok ] || tail -40 "$log"
done
exit $status
