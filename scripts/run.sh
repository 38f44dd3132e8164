#!/usr/bin/env bash
# The main job: set up (Debian packages, build) and synthesize the paper's controller.
# Usage: scripts/run.sh [config.json] [extra synth args...]   (default configs/paper.json)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
"$here/scripts/setup.sh" "$here/build"
config=${1:-"$here/configs/paper.json"}
shift || true
cd "$here"
exec "$here/build/boostdesign" synth "$config" "$@"
