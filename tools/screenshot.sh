#!/usr/bin/env bash
# Make docs/viewer.png from a real physics run: paper_table1_physics logged to an .rrd, opened in
# a headless rerun viewer (its offscreen renderer: no X server needed), which is left until its
# start-up notification toasts have faded, then asked for a screenshot over gRPC. The recording's
# own blueprint frames the 3-D view on the machine and the sphere. Needs the rerun CLI and the
# Python SDK from PyPI rerun-sdk==0.36.3 (the same venv) and Debian's mesa-vulkan-drivers for
# lavapipe. Not part of CI.
#
# Usage: tools/screenshot.sh [RERUN_CLI]   (env: PYTHON, SCENARIO, SIZE, PORT, SETTLE_S)
set -euo pipefail
cd "$(dirname "$0")/.."
rerun_cli="${1:-${RERUN_CLI:-rerun}}"
python="${PYTHON:-python3}"
scenario="${SCENARIO:-scenarios/paper_table1_physics.toml}"
size="${SIZE:-1600x900}"
port="${PORT:-9877}"
# Toasts last a few seconds after the last log line of the start-up; wait well past that.
settle="${SETTLE_S:-30}"
out=out/screenshot
rrd="$out/$(basename "$scenario" .toml).rrd"
mkdir -p docs "$out"
cargo run --release -- run "$scenario" --out "$out" --rrd "$rrd" > /dev/null
rm -f "$out/viewer.png"
# In its own process group: a wrapper (pip's `rerun` entry point) and the viewer stop together.
RERUN_ANALYTICS=0 setsid "$rerun_cli" --headless --bind 127.0.0.1 --port "$port" --renderer vulkan \
  --window-size "$size" --hide-welcome-screen "$rrd" > "$out/viewer.log" 2>&1 &
viewer=$!
trap 'kill -- -"$viewer" 2> /dev/null || true' EXIT
sleep "$settle"
"$python" - "$port" "$PWD/$out/viewer.png" <<'EOF'
import sys
from rerun.experimental import ViewerClient

ViewerClient.connect(f"rerun+http://127.0.0.1:{sys.argv[1]}/proxy").save_screenshot(sys.argv[2])
EOF
for _ in $(seq 60); do
  [ -s "$out/viewer.png" ] && break
  sleep 1
done
[ -s "$out/viewer.png" ] || { echo "no screenshot: see $out/viewer.log" >&2; exit 1; }
sleep 1
cp "$out/viewer.png" docs/viewer.png
echo "wrote docs/viewer.png"
