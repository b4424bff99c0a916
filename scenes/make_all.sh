#!/usr/bin/env bash
# Regenerates every scene in scenes/ from its generator script. The generators are deterministic:
# running this on an unchanged checkout leaves `git status` clean (tests/test_scene_suite.py checks it).
#
#   bash scenes/make_all.sh            # with .venv/bin/python if present, else python3
#   PYTHON=python3.12 bash scenes/make_all.sh
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-}
if [ -z "$PY" ]; then
    if [ -x .venv/bin/python ]; then PY=.venv/bin/python; else PY=python3; fi
fi
"$PY" scenes/cornell.py --out scenes/cornell.gltf
"$PY" scenes/cornell.py --out scenes/cornell_static.gltf --static
"$PY" scenes/room.py --out scenes/room.gltf
"$PY" scenes/chess.py --out scenes/chess.gltf
"$PY" scenes/basement.py --out scenes/basement.gltf
"$PY" scenes/features.py --out-dir scenes/features
