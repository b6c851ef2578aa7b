#!/usr/bin/env bash
# Fit the as-built rigs' unknowns to the thesis's Table D.1 and Tables 5.1-5.4 and write
# ros2_ws/src/tpsys_host/rigs/{air,ball}_y_as_built.yaml (then rebuilds the workspace).
# Arguments pass to `ros2 run tpsys_host fit` (--generations, --population, --seed, ...).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup.sh"
# shellcheck disable=SC1091
. "$root/scripts/env.sh"
ros2_fit="$root/ros2_ws/install/tpsys_host/lib/tpsys_host/fit"
"$ros2_fit" --output-dir "$root/ros2_ws/src/tpsys_host/rigs" "$@"
"$root/scripts/setup.sh"
