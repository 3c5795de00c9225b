#!/usr/bin/env bash
# The robot PC: the robot service, a client of the workstation's hub (common.sh: HUB, IDENTITIES).
# ROBOT_BACKEND picks the driver (default sim, the simulated arm); extra arguments go to it.
# A Franka arm: ROBOT_BACKEND=franka ROBOT_IP=<the FCI address> (the robot PC needs `make franka`
# and a PREEMPT_RT kernel; the arm model defaults to the FR3, ARM=panda for a Panda).
set -euo pipefail
cd "$(dirname "$0")/../.."
source deploy/hosts/common.sh
identity robot
ARM_ARGS=()
[[ -n "${ARM:-}" ]] && ARM_ARGS=(--arm "$ARM")
IP_ARGS=()
[[ -n "${ROBOT_IP:-}" ]] && IP_ARGS=(--robot-ip "$ROBOT_IP")
exec "$PYTHON" -m services.robot --connect "$ENDPOINT" "${ID[@]}" \
    --backend "${ROBOT_BACKEND:-sim}" "${IP_ARGS[@]}" "${ARM_ARGS[@]}" "$@"
