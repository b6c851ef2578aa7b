#!/usr/bin/env bash
# Re-record the regression bags in test/bags/data through the three-node graph.
# Run this only after an intended change of the plant, servo or host cores, and say in
# the commit message why the recorded behaviour changed.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/scripts/setup.sh"
# shellcheck disable=SC1091
. "$root/scripts/env.sh"
orchestrate="$root/ros2_ws/install/tpsys_host/lib/tpsys_host/orchestrate"
for case in "air_y smoke" "ball_y smoke" "air_y air_loss"; do
  read -r rig scenario <<< "$case"
  out="$root/test/bags/data/${rig}_${scenario}"
  rm -rf "$out"
  "$orchestrate" --rig "$rig" --scenario "$scenario" --record "$out"
done
