#!/usr/bin/env bash
# Wheels for the project's pure-Python dependencies that the GPU machine's image lacks, at the
# versions installed here (the ones CI tests), into .device/extra. Run once from the
# repository root, after ../shared/device/stage.sh, with the project's environment active;
# the first device call then carries .device/extra, and campaign.sh installs it.
# It also moves the staged wheels that MJX (impl="jax"), Brax and the harness never import
# (mujoco_warp, OpenGL, glfw, flask) from .device/wheels into .device/wheels-warp: the
# committed results make the tracked tree ~23 MiB (31 MiB before reports linked their PNGs,
# session 52), and the tree with every wheel (~31 MiB more) nears a call's 64 MiB. The call
# that carries warp's parts carries that folder too, and campaign.sh installs it.
set -euo pipefail
pkgs=(tyro docstring-parser typeguard typing-extensions)
pins=()
for p in "${pkgs[@]}"; do
  v=$(python3 -m pip show "$p" 2>/dev/null | sed -n 's/^Version: //p')
  [ -n "$v" ] || { echo "device_extra.sh: $p is not installed here; install the project first" >&2; exit 1; }
  pins+=("$p==$v")
done
rm -rf .device/extra && mkdir -p .device/extra
python3 -m pip download -q --no-deps --only-binary=:all: --python-version 3.12 -d .device/extra "${pins[@]}"
ls .device/extra
mkdir -p .device/wheels-warp
for w in mujoco_warp pyopengl glfw flask flask_cors; do
  for f in .device/wheels/"$w"-*.whl; do [ -f "$f" ] && mv "$f" .device/wheels-warp/; done
done
ls .device/wheels-warp
