#!/usr/bin/env bash
# Set up, then run the closed-loop demo: three nodes in three processes over DDS, a sine and a
# square tracked with PI and with the adaptive law, ending in a table of tracking errors.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup_venv.sh"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
exec "$root/.venv/bin/piezo" demo "$@"
