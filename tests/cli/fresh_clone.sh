#!/usr/bin/env bash
# Usage: fresh_clone.sh SOURCE_DIR
# Clones the committed tree into a temporary folder and runs the README's
# first command there (set-up, build, main job), then checks its outputs.
# Labelled slow: it builds hrad from scratch (a few minutes).
set -euo pipefail
src=$1
dir=$(mktemp -d); trap 'rm -rf "$dir"' EXIT
git clone -q "$src" "$dir/hrad"
cd "$dir/hrad"
tools/run-default-scene.sh "$dir/out" > "$dir/log" 2>&1 || { tail -30 "$dir/log"; exit 1; }
for f in cornell.glb cornell_lit.glb cornell.png cornell_preview.png stats.json; do
  [ -s "$dir/out/$f" ] || { echo "FAIL: $f missing or empty"; exit 1; }
done
# The solve counts the polygons of the scene as loaded (the Cornell box's 17,
# its ceiling cut around the light: 20), which is what hrad info reports.
build/tools/hrad info --json "$dir/out/cornell.glb" > "$dir/info.json"
python3 -c "import json,sys; s=json.load(open('$dir/out/stats.json')); i=json.load(open('$dir/info.json')); sys.exit(0 if s['input_polygons'] == i['input_polygons'] == 20 and s['links'] > 0 else 1)" \
  || { echo "FAIL: stats.json"; cat "$dir/out/stats.json" "$dir/info.json"; exit 1; }
echo "fresh clone: main job wrote $(ls "$dir/out" | tr '\n' ' ')"
