#!/usr/bin/env bash
# Set up if needed, then run the performance benchmarks (not a test): they print their
# figures and write benchmarks/results/latest.json.  Arguments go to benchmarks/benchmark.py;
# with --soak first, the soak benchmark runs instead (benchmarks/soak.py, ~10 minutes,
# results in benchmarks/results/soak.json).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/scripts/setup.sh"
# shellcheck disable=SC1091
. "$root/scripts/env.sh"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-97}"
if [ "${1:-}" = "--soak" ]; then
  shift
  exec python "$root/benchmarks/soak.py" "$@"
fi
exec python "$root/benchmarks/benchmark.py" "$@"
