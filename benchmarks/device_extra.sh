#!/usr/bin/env bash
# Wheels for the project's pure-Python dependencies that the GPU machine's image lacks, at the
# versions installed here (the ones CI tests), into .device/extra. Run once from the
# repository root, after ../shared/device/stage.sh, with the project's environment active;
# the first device call then carries .device/extra, and campaign.sh installs it.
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
