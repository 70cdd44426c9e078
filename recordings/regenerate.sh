#!/usr/bin/env bash
# Regenerate the embedded recordings byte-identically: bash recordings/regenerate.sh [OUTDIR]
# (default: this folder). The sample is the paper's scene and dialogue at reduced sensor
# rates (Kinect 5 Hz, 1394 camera 2 Hz, laser 10 Hz, tf 1 Hz) to stay a few MB; record
# full-rate sessions with `kejia record --sim table1 --duration S -o FILE.mcap`.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
out="${1:-$here}"
kejia="${KEJIA:-$here/../.venv/bin/kejia}"
"$kejia" record --sim table1 --duration 4.4 --seed 1 \
  --rgb jpeg --depth png --compression zstd \
  --source-option rates=kinect=5,camera1394=2,laser=10,tf=1 \
  --quiet --overwrite -o "$out/table1.mcap"
