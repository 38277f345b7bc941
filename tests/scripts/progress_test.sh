#!/usr/bin/env bash
# scripts/progress.py (scripts/demo's progress lines) on synthetic service logs:
# trials done / total from learning's "learning started" and "ilc trial" lines
# (failed trials not counted), the ETA from their timestamps (4 trials in 2 s:
# 0.5 s each, 2 left: 1.0 s), stages that passed between polls in order, the
# outcome of "campaign finished" and of "campaign failed".
#   progress_test.sh <source dir>
set -euo pipefail
SRC="$1"
fail() { echo "FAIL: $*" >&2; exit 1; }
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
ts() { echo "ts=2026-01-01T10:00:0$1.000Z"; }
{
  echo "$(ts 0) service=learning level=info msg=\"learning started\" campaign=7 motions=2 iterations=3 motions_done=0 iteration=0"
  echo "$(ts 0) service=learning level=info msg=\"ilc trial\" motion=r1 iteration=1 rms_mm=9 ok=true replayed=false reason=\"\""
  echo "$(ts 1) service=learning level=info msg=\"ilc trial\" motion=r1 iteration=2 rms_mm=5 ok=false replayed=false reason=\"timeout\""
  echo "$(ts 1) service=learning level=info msg=\"ilc trial\" motion=r1 iteration=2 rms_mm=5 ok=true replayed=false reason=\"\""
  echo "$(ts 1) service=learning level=info msg=\"ilc trial\" motion=r1 iteration=3 rms_mm=2 ok=true replayed=false reason=\"\""
  echo "$(ts 2) service=learning level=info msg=\"ilc trial\" motion=r2 iteration=1 rms_mm=9 ok=true replayed=false reason=\"\""
} > "$tmp/learning.log"
{
  echo "$(ts 0) service=supervisor level=info msg=\"campaign state\" state=wait_services detail=\"\" campaign=7"
  echo "$(ts 0) service=supervisor level=info msg=\"campaign state\" state=learning detail=\"\" campaign=7"
  echo "$(ts 2) service=supervisor level=info msg=\"motion learned\" motion=r1"
} > "$tmp/supervisor.log"
out=$(python3 "$SRC/scripts/progress.py" "$tmp" 999999999)
echo "$out"
echo "$out" | grep "starting " >/dev/null || fail "no starting line"
echo "$out" | grep "learning   4/6 ILC trials, 1/2 motions learned, .*ETA 1.0 s" >/dev/null || fail "learning progress or ETA wrong"
echo "$out" | grep "campaign did not finish" >/dev/null || fail "an unfinished campaign not said"
{
  echo "$(ts 3) service=supervisor level=info msg=\"campaign state\" state=signature detail=\"\" campaign=7"
  echo "$(ts 3) service=supervisor level=info msg=\"campaign state\" state=plan detail=\"\" campaign=7"
  echo "$(ts 3) service=supervisor level=info msg=\"plan received\" t_opt_s=0.5"
  echo "$(ts 3) service=supervisor level=info msg=\"campaign state\" state=execute detail=ff_fb campaign=7"
  echo "$(ts 4) service=supervisor level=info msg=\"optimum executed\" id=ff_fb"
} >> "$tmp/supervisor.log"
cp "$tmp/supervisor.log" "$tmp/supervisor.running"
out=$(python3 "$SRC/scripts/progress.py" "$tmp" 999999999)
echo "$out"
stages=$(echo "$out" | sed -n 's/^  \[ *[0-9.]* s\] \([a-z]*\) .*/\1/p' | tr '\n' ' ')
[ "$stages" = "starting learning signature plan execute " ] || fail "stages '$stages', expected starting learning signature plan execute"
echo "$out" | grep "execute    1/2 executions (FF+FB, FB only), T_opt 0.500 s" >/dev/null || fail "execute progress wrong"
echo "$(ts 5) service=supervisor level=info msg=\"campaign finished\" ok=true t_opt_s=0.5 wall_s=5 trials=8 out_dir=out failure=\"\"" >> "$tmp/supervisor.log"
python3 "$SRC/scripts/progress.py" "$tmp" 999999999 | grep "campaign finished: 8 trials, T_opt 0.5 s, campaign wall time 5 s" >/dev/null ||
  fail "finished campaign not said"
cp "$tmp/supervisor.running" "$tmp/supervisor.log"
echo "$(ts 5) service=supervisor level=error msg=\"campaign failed\" state=execute reason=\"gateway lost\"" >> "$tmp/supervisor.log"
python3 "$SRC/scripts/progress.py" "$tmp" 999999999 | grep "campaign FAILED in stage execute: gateway lost" >/dev/null ||
  fail "failed campaign not said"
echo "ok: progress lines, ETA, stages in order, finished and failed"
