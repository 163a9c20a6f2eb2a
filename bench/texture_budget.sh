#!/usr/bin/env bash
# Time against budget with the radiosity textures paged (the default) and
# in memory (--no-page-textures), alternately at each budget, on one scene:
# a markdown table of time, rays, links, textures in memory, chunks read
# back, peak RSS (/usr/bin/time) and the resident peak the budget counts.
# Usage: bench/texture_budget.sh HRAD SCENE BUDGET...   (e.g. build/tools/hrad mh.glb 12MiB 24MiB)
set -euo pipefail
hrad="$1"; scene="$2"; shift 2
work="$(mktemp -d)"; trap 'rm -rf "$work"' EXIT
echo "| budget | textures | time | rays | links | textures in memory | chunks read back | peak RSS | resident peak / budget |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"
for budget in "$@"; do
  for mode in paged core; do
    flag=(); [ "$mode" = core ] && flag=(--no-page-textures)
    /usr/bin/time -f "%M" -o "$work/rss" "$hrad" -q solve "$scene" --algorithm shoot --memory "$budget" "${flag[@]}" \
      -o "$work/lit.glb" --stats "$work/s.json" 2>/dev/null
    python3 - "$work/s.json" "$work/rss" "$budget" "$mode" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); rss_kb = int(open(sys.argv[2]).read().split()[-1])
print(f"| {sys.argv[3]} | {'paged' if sys.argv[4] == 'paged' else 'in memory'} | {s['time_s']:.1f} s | {s['rays']:,} | {s['links']:,} | "
      f"{s['mem_textures_bytes'] / 1e6:.1f} MB | {s['texture_chunks_read']:,} | {rss_kb / 1024:.1f} MiB | "
      f"{s['mem_resident_peak_bytes'] / s['mem_budget_bytes']:.2f} |")
PY
  done
done
