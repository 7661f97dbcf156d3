#!/usr/bin/env bash
# Set up, then run ruff and the whole test suite: the offline core, the packaging and the command
# line in parallel (two workers), then the tests over real DDS (marked `ros`) one at a time, so
# that their timing has the machine to itself. Arguments go to both pytest runs.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup_venv.sh"
cd "$root"
.venv/bin/ruff check .
ran=0
for half in "-n 2 -m not_ros" "-p no:xdist -m ros"; do
  read -r plugin workers marker selection <<<"$half"
  [ "$selection" = not_ros ] && selection="not ros"
  status=0
  .venv/bin/python -m pytest -q "$plugin" "$workers" "$marker" "$selection" "$@" || status=$?
  case "$status" in
    0) ran=1 ;;
    5) ;;  # the arguments selected no test of this half
    *) exit "$status" ;;
  esac
done
[ "$ran" = 1 ] || { echo "no test selected" >&2; exit 5; }
