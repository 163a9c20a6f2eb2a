#!/usr/bin/env bash
# Usage: hall_count.sh HRAD PRESET TARGET
# Generates a hall preset, reads it back with `hrad info --json`, and checks
# that its input polygon count is within 5% of TARGET. Also records peak RSS
# of generation (must stay under 2 GiB for the streamed generator).
set -euo pipefail
hrad=$1 preset=$2 target=$3
dir=$(mktemp -d); trap 'rm -rf "$dir"' EXIT
/usr/bin/time -f "%M" -o "$dir/rss" "$hrad" -q generate hall --preset "$preset" -o "$dir/h.glb"
rss_kib=$(cat "$dir/rss")
echo "generate $preset: peak RSS $((rss_kib / 1024)) MiB"
[ "$rss_kib" -lt $((2 * 1024 * 1024)) ] || { echo "FAIL: generation used more than 2 GiB"; exit 1; }
n=$("$hrad" -q info --json "$dir/h.glb" | python3 -c 'import json,sys; print(json.load(sys.stdin)["input_polygons"])')
echo "$preset: $n input polygons (target $target)"
python3 -c "import sys; n,t=$n,$target; sys.exit(0 if abs(n-t) <= 0.05*t else 1)" || { echo "FAIL: not within 5%"; exit 1; }
