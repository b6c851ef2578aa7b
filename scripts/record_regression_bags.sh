#!/usr/bin/env bash
# Re-record the regression bags in test/bags/data through the three-node graph, and print
# for each what changed (its metrics before and after).  Run this only after an intended
# change of the plant, servo or host cores, and say in the commit message why the
# recorded behaviour changed.  Arguments: the cases to re-record ("rig/scenario"; default
# all of them).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/scripts/setup.sh"
# shellcheck disable=SC1091
. "$root/scripts/env.sh"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-96}"
bin="$root/ros2_ws/install/tpsys_host/lib/tpsys_host"
data="$root/test/bags/data"
cases=("$@")
if [ ${#cases[@]} -eq 0 ]; then
  mapfile -t cases < "$data/cases.txt"
fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
for case in "${cases[@]}"; do
  rig="${case%/*}" scenario="${case#*/}"
  name="${rig}_${scenario}" out="$data/${rig}_${scenario}"
  echo "== $name"
  "$bin/orchestrate" --rig "$rig" --scenario "$scenario" --record "$work/$name" \
    --log-dir "$work/$name.logs" > "$work/$name.out" || { cat "$work/$name.out"; exit 1; }
  if [ -d "$out" ] && "$bin/bag" diff "$out" "$work/$name"; then
    :
  else
    echo "(no earlier bag to compare with: the new one's metrics)"
    "$bin/bag" metrics "$work/$name"
  fi
  rm -rf "$out"
  mv "$work/$name" "$out"
done
du -ch "$data"/*/*.mcap | tail -1
