#!/usr/bin/env bash
# A scene solved under a HARD memory limit smaller than its in-core solve
# needs (doc/memory_cap.md):
#   (a) the in-core shooting solve under the limit, --memory none (expected: killed)
#   (b) the --memory BUDGET --store solve under it     (expected: finishes)
#   (c) the in-core solve without a limit               (error reference)
#   (d) the defaults under it: no --memory, no --algorithm (expected:
#       finishes, out of core under the budget the limit leaves)
# For each: exit status, peak RSS (--stats peak_rss_bytes and /usr/bin/time
# -v), wall time, the limit mechanism's own peak (cgroup v1
# memory.max_usage_in_bytes, page cache included) and, for (b), the store's
# size (du -sb).
#
# The limit: a cgroup v1 memory controller when /sys/fs/cgroup/memory is
# writable (memory.limit_in_bytes, and memory.memsw.limit_in_bytes where
# present, so that swap is no way out), else prlimit --as (address space,
# which is not resident memory: a cruder limit, said so in the output).
#
# Usage: bench/memory_cap.sh HRAD SCENE LIMIT_MIB BUDGET [extra solve args]
#   e.g. bench/memory_cap.sh build/tools/hrad mh.glb 80 12MiB
# Outputs go to the current directory: incore.glb/json, capped.glb/json,
# free.glb/json, the store cap-store/ and *.time (/usr/bin/time -v).
# With REF=ref.json (hrad reference) in the environment, capped.glb and
# free.glb are compared against it (hrad compare --json).
set -euo pipefail
if [ $# -lt 4 ]; then
  echo "usage: $0 HRAD SCENE LIMIT_MIB BUDGET [extra solve args]" >&2
  exit 2
fi
hrad="$1"; scene="$2"; limit_mib="$3"; budget="$4"; shift 4
extra=("$@")
limit=$((limit_mib * 1024 * 1024))
store=cap-store
cgroot=/sys/fs/cgroup/memory
cg=""

mechanism=prlimit
if [ -d "$cgroot" ] && [ -w "$cgroot" ] && mkdir "$cgroot/hrad-cap-$$" 2>/dev/null; then
  cg="$cgroot/hrad-cap-$$"
  mechanism=cgroup-v1
  rmdir "$cg"
fi
cleanup() { if [ -n "$cg" ] && [ -d "$cg" ]; then rmdir "$cg" 2>/dev/null || true; fi; }
trap cleanup EXIT
echo "limit: ${limit_mib} MiB ($limit bytes) via $mechanism"
[ "$mechanism" = prlimit ] && echo "  (prlimit --as caps address space, not RSS: a mapping-heavy run may fail below its RSS)"

# run_limited NAME CMD...: CMD under the limit, with /usr/bin/time -v into
# NAME.time; sets rc and cg_peak (bytes, or "-").
run_limited() {
  local name="$1"; shift
  cg_peak="-"
  set +e
  if [ "$mechanism" = cgroup-v1 ]; then
    mkdir "$cg"
    # memory.limit_in_bytes first: memsw must not be below it.
    echo "$limit" > "$cg/memory.limit_in_bytes"
    [ -e "$cg/memory.memsw.limit_in_bytes" ] && echo "$limit" > "$cg/memory.memsw.limit_in_bytes"
    ( echo "$BASHPID" > "$cg/cgroup.procs" && exec /usr/bin/time -v -o "$name.time" "$@" )
    rc=$?
    cg_peak=$(cat "$cg/memory.max_usage_in_bytes")
    grep -E '^(oom_kill|under_oom) ' "$cg/memory.oom_control" | tr '\n' ' ' > "$name.oom" || true
    echo "$(cat "$cg/memory.failcnt")" > "$name.failcnt"
    rmdir "$cg" 2>/dev/null || { sleep 1; rmdir "$cg" 2>/dev/null; } || true
  else
    prlimit --as="$limit" /usr/bin/time -v -o "$name.time" "$@"
    rc=$?
  fi
  set -e
}

run_free() {
  local name="$1"; shift
  set +e
  /usr/bin/time -v -o "$name.time" "$@"
  rc=$?
  set -e
  cg_peak="-"
}

# report NAME: one line of figures from NAME.time and NAME.json
report() {
  local name="$1" label="$2" lim="$3"
  local maxrss wall stat_rss store_b oom status
  maxrss=$(awk -F': ' '/Maximum resident set size/ {print $2}' "$name.time" 2>/dev/null || true)
  wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {print $2}' "$name.time" 2>/dev/null || true)
  status=$(grep -E 'Command terminated by signal|Exit status' "$name.time" 2>/dev/null | tr '\n' ' ' || true)
  stat_rss="-"
  if [ -s "$name.json" ] && [ "$rc" -eq 0 ]; then
    stat_rss=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1])).get("peak_rss_bytes", "-"))' "$name.json")
  fi
  store_b="-"
  { [ "$name" = capped ] || [ "$name" = auto ]; } && [ -d "$store" ] && store_b=$(du -sb "$store" | cut -f1)
  oom=""; [ -f "$name.oom" ] && oom="$(cat "$name.oom")failcnt $(cat "$name.failcnt")"
  printf '%s\n' "$label"
  printf '  limit %s, exit %s (%s) %s\n' "$lim" "$rc" "${status:-no time report}" "$oom"
  printf '  peak RSS: --stats %s B, time -v %s KB; cgroup max_usage %s B\n' "$stat_rss" "${maxrss:--}" "$cg_peak"
  printf '  wall %s; store %s B\n' "${wall:--}" "$store_b"
}

rm -rf "$store" incore.json capped.json free.json

# --memory none: in core whatever the limit (without it the solve plans
# against the limit it finds and goes out of core, as (d) shows).
run_limited incore "$hrad" -q solve "$scene" --algorithm shoot --memory none -o incore.glb --stats incore.json "${extra[@]}"
report incore "(a) in-core shoot, limited" "${limit_mib} MiB"

run_limited capped "$hrad" -q solve "$scene" --algorithm shoot --memory "$budget" --store "$store" \
  -o capped.glb --stats capped.json "${extra[@]}"
report capped "(b) shoot --memory $budget --store $store, limited" "${limit_mib} MiB"

run_free free "$hrad" -q solve "$scene" --algorithm shoot --memory none -o free.glb --stats free.json "${extra[@]}"
report free "(c) in-core shoot, no limit" "none"

rm -rf "$store"
run_limited auto "$hrad" -q solve "$scene" --store "$store" -o auto.glb --stats auto.json "${extra[@]}"
report auto "(d) the defaults (no --memory, no --algorithm), limited" "${limit_mib} MiB"
[ -s auto.json ] && python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print("  plan:", d["memory_plan"], "limit", d["memory_limit_bytes"], "(" + d["memory_limit_source"] + "), budget", d["mem_budget_bytes"], "in-core estimate", d["memory_in_core_estimate_bytes"])' auto.json

if [ -n "${REF:-}" ]; then
  for f in capped free auto; do
    [ -s "$f.glb" ] || continue
    echo "compare $f.glb $REF:"
    "$hrad" compare "$f.glb" "$REF" --json > "$f.compare.json"
    python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print("  ", {k: v for k, v in d.items() if not isinstance(v, (list, dict))})' "$f.compare.json"
  done
fi
