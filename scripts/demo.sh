#!/usr/bin/env bash
# Install pathsweep into .venv (building the Rust core) and render the demo animation,
# a glass sphere moving through a Cornell box for 2 s, into demo-out/.
set -euo pipefail
cd "$(dirname "$0")/.."

source scripts/install.sh ""

echo "rendering scenes/cornell.gltf into demo-out/"
.venv/bin/pathsweep render scenes/cornell.gltf --out demo-out \
    --resolution 160x160 --spp 32 --frames 0:61 "$@"
echo "frames in demo-out/frames/, video demo-out/animation.mp4, statistics demo-out/render.json"
