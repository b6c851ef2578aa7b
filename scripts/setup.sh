#!/usr/bin/env bash
# Set up the workspace if needed: venv, pinned pip requirements, colcon build.
# Idempotent: each stage is skipped when its inputs have not changed.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
# One setup at a time per checkout (tests and scripts may start concurrently).
exec 9>"$root/.setup.lock"
flock 9
python="${PYTHON:-python3.11}"
venv="$root/.venv"

if [ ! -x "$venv/bin/python" ]; then
  echo "== creating $venv with $python"
  "$python" -m venv "$venv"
fi
requirements_hash="$(sha256sum requirements.txt | cut -d' ' -f1)"
if [ "$(cat "$venv/.requirements-hash" 2>/dev/null)" != "$requirements_hash" ]; then
  echo "== installing requirements.txt"
  # (this machine kind's pip configuration names index folders that may not exist:
  # drop pip's warnings about them, keep everything else)
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r requirements.txt \
    2> >(grep -v 'is ignored: it is neither a file nor a directory' >&2)
  echo "$requirements_hash" > "$venv/.requirements-hash"
fi

source_hash="$( (cd ros2_ws/src && find . -type f ! -name '*.pyc' ! -path '*/__pycache__/*' \
  -print0 | sort -z | xargs -0 sha256sum) | sha256sum | cut -d' ' -f1)"
stamp="ros2_ws/install/.source-hash"
if [ "$(cat "$stamp" 2>/dev/null)" != "$source_hash" ]; then
  echo "== colcon build"
  (
    # shellcheck disable=SC1091
    . "$venv/bin/activate"
    export AMENT_PREFIX_PATH="$VIRTUAL_ENV" CMAKE_PREFIX_PATH="$VIRTUAL_ENV"
    cd ros2_ws
    mkdir -p log
    if ! colcon --log-base log build --event-handlers console_cohesion- console_stderr- \
        status- console_start_end- --cmake-args -DBUILD_TESTING=OFF -Wno-dev \
        > log/setup-build.txt 2>&1; then
      cat log/setup-build.txt
      echo "colcon build failed (log: ros2_ws/log/setup-build.txt)" >&2
      exit 1
    fi
  )
  # The plant's numba kernels compile on first use (~5 s) into the install space's cache:
  # do it once here, not in every node and test process that starts first.
  echo "== compiling the plant kernels"
  (
    # shellcheck disable=SC1091
    . "$root/scripts/env.sh"
    python -c 'from tpsys_host.rigs import load_rig, rig_file
from ywagon_plant.plant_model import WagonPlant
for rig in ("air_y", "ball_y", "x_axis", "air_y_as_built"):
    WagonPlant(load_rig(rig_file(rig)).plant).update(1.0)'
  )
  echo "$source_hash" > "$stamp"
fi
