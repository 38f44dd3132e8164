#!/usr/bin/env bash
# The test job: the same setup as scripts/run.sh, then the whole suite through CTest; then the
# whole suite again built with AddressSanitizer + UndefinedBehaviorSanitizer (preset
# debug-asan-ubsan), then every libFuzzer target for FUZZ_SECONDS each (default 20).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
jobs=$(nproc)
"$here/scripts/setup.sh" "$here/build"
ctest --test-dir "$here/build" --no-tests=error --output-on-failure -j"$jobs"

# Sanitized suite. The test preset sets ASAN_OPTIONS/UBSAN_OPTIONS (halt on the first finding).
cmake --preset debug-asan-ubsan -S "$here"
cmake --build "$here/build-asan" -j"$jobs"
start=$(date +%s)
(cd "$here" && ctest --preset debug-asan-ubsan -j"$jobs")
echo "test: ASan/UBSan suite in $(( $(date +%s) - start )) s"

"$here/scripts/fuzz.sh" "${FUZZ_SECONDS:-20}"
