#!/usr/bin/env bash
# Link branches evaluated again (--no-page-branches) against read back from
# the last shot's log (the default) on one scene and
# budget, alternately, twice: time, rays, peak RSS and store figures. The
# lit scenes are not compared here: --no-page-branches also gives the pools
# the log's 1/32 of the budget (PagingTest checks the same bits where both
# take it).
# Usage: bench/paging.sh HRAD SCENE BUDGET   (e.g. build/tools/hrad sh.glb 6MiB)
set -euo pipefail
hrad="$1"; scene="$2"; budget="$3"
work="$(mktemp -d)"; trap 'rm -rf "$work"' EXIT
for round in 1 2; do
  for mode in core paged; do
    flag=(); [ "$mode" = core ] && flag=(--no-page-branches)
    /usr/bin/time -f "$mode round $round: %e s wall, %M KB peak RSS" "$hrad" -q solve "$scene" --algorithm shoot \
      --memory "$budget" "${flag[@]}" -o "$work/$mode.glb" --stats "$work/$mode.json" 2>&1 | tail -1
    python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); print("  ", {k: s[k] for k in ["time_s", "rays", "store_io_s", "store_bytes", "paged_branch_lookups", "paged_branches_written", "paged_transfers_read"]})' "$work/$mode.json"
  done
done
