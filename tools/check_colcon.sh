#!/usr/bin/env bash
# Build the package with colcon as a ROS workspace would, and check the installed executables.
# colcon is the test set-up's (setup.py's `test` extra, which scripts/setup_venv.sh installs):
# COLCON, else the one on PATH. It needs no ROS install.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
colcon="${COLCON:-$(command -v colcon || true)}"
if [ -z "$colcon" ]; then
  echo "colcon not found: install the test extra (scripts/setup_venv.sh, or pip install -e '.[test]')" >&2
  exit 1
fi
ws="$(mktemp -d "${TMPDIR:-/tmp}/piezo_ws.XXXXXX")"
trap 'rm -rf "$ws"' EXIT
mkdir -p "$ws/src"
# A copy, not a symlink: colcon must see only the files a checkout has (no .venv, no build/).
tar -C "$root" --exclude=.git --exclude=.venv --exclude=build --exclude=install --exclude=log \
  --exclude=__pycache__ -cf - . | (mkdir -p "$ws/src/piezo_control" && tar -C "$ws/src/piezo_control" -xf -)
(cd "$ws" && "$colcon" build --event-handlers console_direct- >"$ws/build.log" 2>&1) || {
  cat "$ws/build.log"; echo "colcon build failed" >&2; exit 1; }
status=0
for file in lib/piezo_control/plant lib/piezo_control/controller \
    lib/piezo_control/reference_generator lib/piezo_control/recorder lib/piezo_control/excitation \
    lib/piezo_control/loop lib/piezo_control/piezo \
    share/ament_index/resource_index/packages/piezo_control share/piezo_control/package.xml \
    share/piezo_control/launch/piezo_control.launch.py share/piezo_control/config/px300_demo.yaml; do
  if [ -e "$ws/install/piezo_control/$file" ]; then
    echo "ok       $file"
  else
    echo "MISSING  $file" >&2
    status=1
  fi
done
for module in piezo_control/ros/nodes/plant.py piezo_control/ros/fastdds_localhost_udp.xml piezo_control/control/laws/adaptive.py piezo_control/plant/stage.py; do
  if compgen -G "$ws/install/piezo_control/lib/python3*/site-packages/$module" >/dev/null; then
    echo "ok       site-packages/$module"
  else
    echo "MISSING  site-packages/$module" >&2
    status=1
  fi
done
exit $status
