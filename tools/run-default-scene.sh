#!/usr/bin/env bash
# Sets up and builds hrad (tools/setup.sh), then runs the main job on the
# built-in default scene (the Cornell box) and writes its results to
# ${1:-out}/: the scene, a rendered image and statistics.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
out="${1:-out}"
mkdir -p "$out"
hrad="${HRAD_BUILD_DIR:-build}/tools/hrad"
"$hrad" generate cornell -o "$out/cornell.glb"
"$hrad" render "$out/cornell.glb" -o "$out/cornell.png"
"$hrad" info "$out/cornell.glb" --json > "$out/stats.json"
echo "wrote $out/cornell.glb $out/cornell.png $out/stats.json"
