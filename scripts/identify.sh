#!/usr/bin/env bash
# Set up if needed, then identify a rig's friction and cogging the way the thesis did
# (Sec. 4.3) and write OUT_DIR/identified.yaml (a servo belief a run loads with
# `scripts/run.sh --rig RIG --params-file OUT_DIR/identified.yaml`),
# OUT_DIR/identification.json and plots.  Usage: scripts/identify.sh --rig RIG OUT_DIR
# [--in-process]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup.sh"
# shellcheck disable=SC1091
. "$root/scripts/env.sh"
exec "$root/ros2_ws/install/tpsys_host/lib/tpsys_host/identify" "$@"
