#!/usr/bin/env bash
# The camera PC: perception, a client of the workstation's hub (common.sh: HUB, IDENTITIES).
# By default it watches the simulated world through the synthetic camera of deploy/perception/
# (as make up does); for a real camera pass its options instead, e.g.
#   deploy/hosts/camera-pc.sh --source camera:0 --camera calib.yml --extrinsics ext.yml --markers m.yml
set -euo pipefail
cd "$(dirname "$0")/../.."
source deploy/hosts/common.sh
identity perception
if [[ $# -eq 0 ]]; then
    set -- --source synthetic --camera deploy/perception/camera.yml \
        --extrinsics deploy/perception/extrinsics.yml --markers deploy/perception/markers.yml \
        --world deploy/perception/world.yml
fi
exec "$PYTHON" -m services.perception --connect "$ENDPOINT" "${ID[@]}" "$@"
