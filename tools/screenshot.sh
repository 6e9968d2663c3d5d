#!/usr/bin/env bash
# Make docs/viewer.png from a real run: the paper's Table 2 scenario logged to an .rrd, then a
# headless rerun viewer screenshot (needs the rerun CLI from PyPI rerun-sdk==0.36.3 and Debian's
# mesa-vulkan-drivers for lavapipe). Not part of CI. Usage: tools/screenshot.sh [RERUN_CLI]
set -euo pipefail
cd "$(dirname "$0")/.."
rerun_cli="${1:-${RERUN_CLI:-rerun}}"
mkdir -p docs out/screenshot
cargo run --release -- run scenarios/paper_table2.toml --out out/screenshot --rrd out/screenshot/paper_table2.rrd > /dev/null
timeout 120 "$rerun_cli" --headless --bind 127.0.0.1 --renderer vulkan --screenshot-to docs/viewer.png \
  --window-size 1200x700 out/screenshot/paper_table2.rrd
echo "wrote docs/viewer.png"
