#!/usr/bin/env bash
# kill -9 at random moments, then resume: the result must be the
# uninterrupted one, byte for byte (the lit scene and its statistics'
# radiosity-dependent counts).
# Usage: kill_resume.sh HRAD KILLS [ALGORITHM] [EPSILON] [MEMORY] [SCENE]
# With MEMORY (shoot --memory) on the Cornell box, link branches are paged
# to the store too: a resumed run reads back what the killed one paged, so
# it casts fewer rays; the radiosity must still be the same, bit for bit.
# SCENE: cornell (the default) or a hall preset (SH, MH, ...), whose
# radiosity textures a budget pages (more than 8 chunks of polygons).
set -euo pipefail
hrad="$1"; kills="$2"; algorithm="${3:-shoot}"; epsilon="${4:-2e-5}"; memory="${5:-}"; scene="${6:-cornell}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cd "$work"
if [ "$scene" = cornell ]; then
  "$hrad" -q generate cornell -o scene.glb
else
  "$hrad" -q generate hall --preset "$scene" -o scene.glb
fi
opts=(--algorithm "$algorithm" --epsilon "$epsilon" --max-iterations 60)
[ -n "$memory" ] && opts+=(--memory "$memory")
[ -n "$memory" ] && [ "$scene" = cornell ] && opts+=(--page-branches)  # the default, named

now() { date +%s.%N; }
# delay FRACTION_PER_MILLE DIVISOR: that share of the uninterrupted time.
delay() { awk -v t="$whole_s" -v f="$1" -v d="$2" 'BEGIN { printf "%.3f", t * f / 1000 / d }'; }
start=$(now)
"$hrad" -q solve scene.glb "${opts[@]}" -o whole.glb --stats whole.json 2>/dev/null
whole_s=$(awk -v a="$start" -v b="$(now)" 'BEGIN { printf "%.3f", b - a }')
echo "uninterrupted: ${whole_s} s"

# The counts that must not change (times and store figures may).
fields() {
  python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); print(s["iterations"], "-" if sys.argv[2] else s["rays"], s["links"], s["elements"], s["texture_nodes"])' "$1" "$memory"
}

RANDOM=$$
ok=0
for ((k = 1; k <= kills; ++k)); do
  rm -rf store resumed.glb resumed.json
  # First run, killed at a random point of the uninterrupted time.
  "$hrad" -q solve scene.glb "${opts[@]}" --checkpoint-share 0 --resume store -o resumed.glb --stats resumed.json \
    2>/dev/null &
  pid=$!
  wait_s=$(delay $((RANDOM % 1000)) 1)
  sleep "$wait_s"
  kill -9 "$pid" 2>/dev/null || true
  done_ok=0
  wait "$pid" 2>/dev/null && done_ok=1
  # Then the same command until one run exits 0 (killed once more, half the time).
  for ((attempt = 0; attempt < 5 && done_ok == 0; ++attempt)); do
    "$hrad" -q solve scene.glb "${opts[@]}" --checkpoint-share 0 --resume store -o resumed.glb --stats resumed.json \
      2>resume.err &
    pid=$!
    if [ "$attempt" -eq 0 ] && [ $((RANDOM % 2)) -eq 0 ]; then
      sleep "$(delay $((RANDOM % 1000)) 2)"
      kill -9 "$pid" 2>/dev/null || true
    fi
    rc=0
    wait "$pid" 2>/dev/null || rc=$?
    if [ "$rc" -eq 0 ]; then
      done_ok=1
    elif [ "$rc" -ne 137 ]; then  # not our kill -9: a failure
      echo "kill $k: a resumed run failed (exit $rc):"; cat resume.err; exit 1
    fi
  done
  [ "$done_ok" -eq 1 ] || { echo "kill $k: no run finished"; exit 1; }
  if cmp -s whole.glb resumed.glb && [ "$(fields whole.json)" = "$(fields resumed.json)" ]; then
    ok=$((ok + 1))
  else
    echo "kill $k (after ${wait_s} s): the resumed result differs"
    fields whole.json; fields resumed.json
  fi
done
echo "$ok of $kills resumed runs gave the uninterrupted result"
[ "$ok" -eq "$kills" ]
