#!/usr/bin/env bash
# The test job: the same setup as scripts/run.sh, then the whole suite through CTest.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
"$here/scripts/setup.sh" "$here/build"
ctest --test-dir "$here/build" --no-tests=error --output-on-failure -j"$(nproc)"
