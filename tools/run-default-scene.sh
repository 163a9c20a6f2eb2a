#!/usr/bin/env bash
# Sets up and builds hrad (tools/setup.sh), then runs the main job on the
# built-in default scene, the Cornell box: generates it, solves it with the
# standard solver, and writes to ${1:-out}/ the scene (cornell.glb), the lit
# scene (cornell_lit.glb, per-vertex _RADIOSITY in W/m^2), the rendered
# solution (cornell.png) and the statistics (stats.json).
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
out="${1:-out}"
mkdir -p "$out"
hrad="${HRAD_BUILD_DIR:-build}/tools/hrad"
"$hrad" generate cornell -o "$out/cornell.glb"
"$hrad" solve "$out/cornell.glb" -o "$out/cornell_lit.glb" --stats "$out/stats.json" --image "$out/cornell.png"
"$hrad" render "$out/cornell.glb" -o "$out/cornell_preview.png"
echo "wrote $out/cornell.glb $out/cornell_lit.glb $out/cornell.png $out/cornell_preview.png $out/stats.json"
