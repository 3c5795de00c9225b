#!/usr/bin/env bash
# The workstation: the hub (listening on the cell network at HUB), the demostore and the engine
# (common.sh: HUB, IDENTITIES). DATA is the store's directory (default recordings). Ctrl-C or
# SIGTERM stops all three; operators run pbd here or anywhere with PBD_CONNECT=$ENDPOINT.
set -euo pipefail
cd "$(dirname "$0")/../.."
source deploy/hosts/common.sh
DATA=${DATA:-recordings}
mkdir -p "$DATA"

pids=()
stop() {
    trap - INT TERM
    # SIGTERM: background children of a script ignore SIGINT; every service handles both.
    kill -TERM "${pids[@]}" 2>/dev/null || true
    wait
}
trap 'stop; exit 0' INT TERM

identity hub
if [[ -z ${IDENTITIES:-} ]]; then ID=(--insecure); fi
"$PYTHON" -m services.hub --listen "$ENDPOINT" "${ID[@]}" &
pids+=($!)
identity demostore
"$PYTHON" -m services.demostore --db "$DATA/demos.sqlite" --connect "$ENDPOINT" "${ID[@]}" &
pids+=($!)
identity engine
"$PYTHON" -m services.engine --connect "$ENDPOINT" --mode "${ENGINE_MODE:-solve}" "${ID[@]}" &
pids+=($!)
wait
