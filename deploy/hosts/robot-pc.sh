#!/usr/bin/env bash
# The robot PC: the robot service, a client of the workstation's hub (common.sh: HUB, IDENTITIES).
# ROBOT_BACKEND picks the driver (default sim, the simulated arm); extra arguments go to it.
set -euo pipefail
cd "$(dirname "$0")/../.."
source deploy/hosts/common.sh
identity robot
exec "$PYTHON" -m services.robot --connect "$ENDPOINT" "${ID[@]}" \
    --backend "${ROBOT_BACKEND:-sim}" "$@"
