#!/usr/bin/env bash
# The pictures of README.md and docs/recording.md (`make pictures`): a scripted run of the
# README's walk-through on a fresh stack (the cup moved and turned, the box in the arm's way, the
# motion executed), then `make shots` of it, and one Experiment 2 task (T3, the moving target),
# each view saved to docs/images/. Needs what `make shots` needs (make shots-deps). ~4 min.
set -euo pipefail
cd "$(dirname "$0")/../.."
PBD=.venv/bin/pbd
ROOT=$(mktemp -d /tmp/pbd-pictures.XXXXXX)
PORT=$(.venv/bin/python -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
export PBD_CONNECT=tcp/127.0.0.1:$PORT
.venv/bin/python -m services.launcher --endpoint "$PBD_CONNECT" --recordings "$ROOT" --no-spares \
    > "$ROOT/up.out" 2>&1 &
LAUNCHER=$!
trap 'kill -INT $LAUNCHER 2>/dev/null || true' EXIT
for _ in $(seq 600); do grep -q "launcher  | up: " "$ROOT/up.out" && break; sleep 1; done
grep -q "launcher  | up: " "$ROOT/up.out" || { tail -20 "$ROOT/up.out"; exit 1; }
$PBD scene move cup --xyz 0.59 -0.03 0.045 --rpy 0 0 120
$PBD watch --until-converged --timeout 30
$PBD robot execute || true   # the picture shows the executed path if it ran
$PBD scene move box --xyz 0.46 0.04 0.15
$PBD watch --until-converged --timeout 30
$PBD robot execute || true   # refused or done: the picture shows the box in the way either way
sleep 1                      # a last camera frame with the projected trajectory
kill -INT $LAUNCHER; wait $LAUNCHER || true
trap - EXIT
RUN=$(ls "$ROOT" | grep -E '^[0-9]{8}T' | tail -1)
.venv/bin/python -m services.launcher.shots --recordings "$ROOT" --run "$RUN" --out "$ROOT/shots"
$PBD eval experiment2 --record -o "$ROOT/experiment2" > /dev/null
.venv/bin/python -m services.launcher.shots "$ROOT/experiment2/rerun/t3.rrd" \
    --out "$ROOT/shots-t3" --views scene energy
cp "$ROOT/shots/run.png" docs/images/run.png
for view in scene camera energy events; do cp "$ROOT/shots/$view.png" "docs/images/$view.png"; done
cp "$ROOT/shots-t3/scene.png" docs/images/experiment2-t3-scene.png
cp "$ROOT/shots-t3/energy.png" docs/images/experiment2-t3-energy.png
ls -l docs/images/*.png
