# shellcheck shell=bash
# Source me: the workspace environment (venv, install space, localhost-only discovery).
# Multi-host discovery is an explicit opt-in: export YWAGON_MULTI_HOST=1 before sourcing.
YWAGON_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export YWAGON_ROOT
# shellcheck disable=SC1091
. "$YWAGON_ROOT/.venv/bin/activate"
if [ -f "$YWAGON_ROOT/ros2_ws/install/setup.bash" ]; then
  # colcon's setup scripts read unset variables: relax nounset while sourcing them.
  case $- in *u*) _ywagon_nounset=1; set +u ;; *) _ywagon_nounset=0 ;; esac
  # shellcheck disable=SC1091
  . "$YWAGON_ROOT/ros2_ws/install/setup.bash"
  [ "$_ywagon_nounset" = 1 ] && set -u
  unset _ywagon_nounset
fi
# install/setup.bash drops the venv (where the ROS wheels live) from AMENT_PREFIX_PATH.
case ":${AMENT_PREFIX_PATH:-}:" in
  *":$VIRTUAL_ENV:"*) ;;
  *) export AMENT_PREFIX_PATH="${AMENT_PREFIX_PATH:+$AMENT_PREFIX_PATH:}$VIRTUAL_ENV" ;;
esac
if [ "${YWAGON_MULTI_HOST:-0}" = "1" ]; then
  export ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET
else
  export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
  unset ROS_STATIC_PEERS  # static peers are contacted whatever the discovery range
fi
unset ROS_LOCALHOST_ONLY
# The cores' matrices are 3x3: OpenBLAS's worker threads add nothing but spin a core
# after each LAPACK call (measured: 1.2 CPUs busy during the unit tests, 1.0 with one).
export OPENBLAS_NUM_THREADS="${OPENBLAS_NUM_THREADS:-1}"
