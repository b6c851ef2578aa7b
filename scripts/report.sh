#!/usr/bin/env bash
# Set up if needed, then run the thesis's experiments on the as-built and the ideal rigs
# and write OUT_DIR/report.md, OUT_DIR/report.json and PNG plots beside the thesis's
# tables.  Usage: scripts/report.sh OUT_DIR [--in-process] [--draws N] [--seed N]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ "$#" -lt 1 ] || [ "${1#-}" != "$1" ]; then
  echo "usage: $0 OUT_DIR [--in-process] [--draws N] [--seed N]" >&2
  exit 2
fi
"$root/scripts/setup.sh"
# shellcheck disable=SC1091
. "$root/scripts/env.sh"
exec "$root/ros2_ws/install/tpsys_host/lib/tpsys_host/report" "$@"
