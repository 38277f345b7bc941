#!/usr/bin/env bash
# Network-namespace tether: namespaces come up, UDP ping-pong over the veth
# (and on loopback inside each), multicast blocked, tether cut/restore, the
# NFQUEUE tool at 10 % loss + 50 ms delay each way measured against its
# settings, and teardown leaving no namespace, veth, rule or process behind.
# Exit 77 (ctest SKIP_RETURN_CODE) when not root or `ip netns` is unusable.
# Traffic only goes to the namespaces' own addresses and their loopback.
#
# usage: netns_test.sh <deploy/netns dir> <undertow_tether binary or "">
set -euo pipefail

NETNS_DIR=$1
TETHER=${2:-}
SKIP=77

skip() { echo "SKIP: $*"; exit $SKIP; }
fail() { echo "FAIL: $*" >&2; exit 1; }
pass() { echo "ok: $*"; }

[ "$(id -u)" -eq 0 ] || skip "needs root (network namespaces)"
command -v ip >/dev/null || skip "iproute2 missing"
command -v iptables >/dev/null || skip "iptables missing"
command -v python3 >/dev/null || skip "python3 missing"
PROBE="ut-probe-$$"
ip netns add "$PROBE" 2>/dev/null || skip "ip netns add not permitted here"
ip netns delete "$PROBE"

ID="t$$"
ID=${ID:0:10}
export UT_NETNS_RUN_DIR=$(mktemp -d /tmp/undertow-netns-test.XXXXXX)
NETNS="$NETNS_DIR/netns.sh"
PY=$(python3 -c 'import sys; print(sys.executable)')  # the interpreter itself, not a shim
ECHO="$PY $NETNS_DIR/udp_echo.py"
PORT=7777
RUN="$UT_NETNS_RUN_DIR/$ID"

host_state() {
  ip netns list | awk '{print $1}' | sort
  ip -o link show | awk -F': ' '{print $2}' | sort
  iptables -S
}
BEFORE=$(host_state)

cleanup() {
  local rc=$?
  "$NETNS" down "$ID" >/dev/null 2>&1 || true
  rm -rf "$UT_NETNS_RUN_DIR"
  exit $rc
}
trap cleanup EXIT

json() { "$PY" -c "import json,sys; print(json.load(sys.stdin)$1)"; }

start_echo() {
  rm -f "$RUN/echo.ready" "$RUN/echo.json"
  "$NETNS" exec "$ID" topside $ECHO server --bind "$TOPSIDE" --port $PORT --stats "$RUN/echo.json" \
    --ready "$RUN/echo.ready" &
  ECHO_PID=$!
  for _ in $(seq 1 100); do [ -f "$RUN/echo.ready" ] && return 0; sleep 0.05; done
  fail "echo server did not start"
}
stop_echo() {  # sets AT_SERVER: datagrams the server received
  kill -TERM "$ECHO_PID"
  wait "$ECHO_PID" || true
  AT_SERVER=$(json '["received"]' < "$RUN/echo.json")
}
# Fast DDS discovery across the tether with the rendered tether profile
# (multicast is blocked in both namespaces: initial peers only).
PROBE=${UNDERTOW_DISCOVERY_PROBE:-}
dds_discovery() {  # $1: label
  [ -n "$PROBE" ] && [ -x "$PROBE" ] || { echo "note: no tether_discovery_probe (Fast DDS): discovery not checked"; return 0; }
  "$NETNS" profile "$ID" > "$RUN/tether_profiles.xml"
  SKIP_DEFAULT_XML_FILE=1 timeout 30 "$NETNS" exec "$ID" topside "$PROBE" "$RUN/tether_profiles.xml" \
    tether_topside undertow_vehicle 10 > "$RUN/probe-topside.out" 2>&1 &
  local topside_pid=$!
  SKIP_DEFAULT_XML_FILE=1 timeout 30 "$NETNS" exec "$ID" vehicle "$PROBE" "$RUN/tether_profiles.xml" \
    tether_vehicle undertow_topside 10 > "$RUN/probe-vehicle.out" 2>&1 || { cat "$RUN"/probe-*.out >&2; fail "$1: vehicle did not discover topside"; }
  # The topside probe lingers after its discovery; wait until it has printed.
  for _ in $(seq 1 200); do grep -q discovered "$RUN/probe-topside.out" && break; sleep 0.05; done
  kill -TERM $topside_pid 2>/dev/null || true
  wait $topside_pid || true
  grep -q discovered "$RUN/probe-topside.out" || { cat "$RUN"/probe-*.out >&2; fail "$1: topside did not discover vehicle"; }
  pass "$1 DDS discovery (initial peers, multicast blocked): vehicle $(grep -o 'after.*' "$RUN/probe-vehicle.out"), topside $(grep -o 'after.*' "$RUN/probe-topside.out")"
}

client() { timeout 60 "$NETNS" exec "$ID" vehicle $ECHO client --target "$TOPSIDE" --port $PORT "$@"; }

# --- up
timeout 30 "$NETNS" up "$ID"
for ns in "ut-vehicle-$ID" "ut-topside-$ID"; do
  ip netns list | awk '{print $1}' | grep -x "$ns" >/dev/null || fail "namespace $ns missing"
  ip -n "$ns" link show lo | grep "UP" >/dev/null || fail "loopback down in $ns"
done
ip -n "ut-vehicle-$ID" link show "utv-$ID" >/dev/null || fail "veth utv-$ID not in the vehicle namespace"
ip -n "ut-topside-$ID" link show "utt-$ID" >/dev/null || fail "veth utt-$ID not in the topside namespace"
! ip link show "utv-$ID" >/dev/null 2>&1 || fail "veth visible in the host namespace"
VEHICLE=$("$NETNS" addr "$ID" vehicle)
TOPSIDE=$("$NETNS" addr "$ID" topside)
! ip -o addr show | grep "$TOPSIDE" >/dev/null || fail "tether address visible in the host namespace"
for ns in "ut-vehicle-$ID" "ut-topside-$ID"; do
  ip netns exec "$ns" iptables -C OUTPUT -d 224.0.0.0/4 -j DROP || fail "no multicast block in $ns"
  ip netns exec "$ns" iptables -C INPUT -d 224.0.0.0/4 -j DROP || fail "no multicast block in $ns"
done
pass "namespaces up: $VEHICLE <-> $TOPSIDE, multicast blocked"

# --- loopback inside a namespace
LOOP=$("$NETNS" exec "$ID" vehicle "$PY" -c '
import socket
a = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); a.bind(("127.0.0.1", 0)); a.settimeout(2)
b = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); b.sendto(b"x", a.getsockname())
print(a.recv(8).decode())')
[ "$LOOP" = x ] || fail "loopback in the vehicle namespace"
pass "loopback works inside the vehicle namespace"

# --- clean ping-pong
start_echo
OUT=$(client --count 50 --interval-ms 2 --linger-s 0.3)
[ "$(echo "$OUT" | json '["received"]')" = 50 ] || fail "clean link lost echoes: $OUT"
pass "clean ping-pong: $OUT"
dds_discovery "clean tether:"

# --- cut / restore
"$NETNS" cut "$ID"
OUT=$(client --count 20 --interval-ms 5 --linger-s 0.3)
[ "$(echo "$OUT" | json '["received"]')" = 0 ] || fail "echoes through a cut tether: $OUT"
pass "cut: $OUT"
"$NETNS" restore "$ID"
OK=0
for _ in $(seq 1 20); do
  OUT=$(client --count 5 --interval-ms 5 --linger-s 0.2)
  [ "$(echo "$OUT" | json '["received"]')" = 5 ] && { OK=1; break; }
  sleep 0.2
done
[ $OK = 1 ] || fail "no echoes after restore: $OUT"
pass "restore: $OUT"
stop_echo

# --- lossy, slow tether
if [ -z "$TETHER" ] || [ ! -x "$TETHER" ]; then
  echo "note: undertow_tether not built (libnetfilter_queue missing): impairment part not run"
else
  LOSS=10 DELAY=50 N=600
  "$NETNS" impair "$ID" --loss $LOSS --delay-ms $DELAY --seed 7 --tether "$TETHER"
  start_echo
  OUT=$(client --count $N --interval-ms 4 --linger-s 0.6)
  stop_echo
  BACK=$(echo "$OUT" | json '["received"]')
  "$PY" - "$N" "$AT_SERVER" "$BACK" "$OUT" "$LOSS" "$DELAY" <<'PY' || fail "impairment outside tolerance"
import json, sys
n, at_server, back = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
out, loss, delay = json.loads(sys.argv[4]), float(sys.argv[5]) / 100, float(sys.argv[6])
forward = 1 - at_server / n
backward = 1 - back / at_server
# Binomial sd at n = 600, p = 0.1 is 0.012: +-0.05 is ~4 sd.
print(f"measured: loss vehicle->topside {forward:.3f}, topside->vehicle {backward:.3f}; "
      f"RTT min {out['rtt_ms_min']:.1f} median {out['rtt_ms_median']:.1f} max {out['rtt_ms_max']:.1f} ms")
ok = abs(forward - loss) <= 0.05 and abs(backward - loss) <= 0.05
# Each way is delayed by at least `delay`; scheduling adds a little.
ok &= out["rtt_ms_min"] >= 2 * delay - 0.5 and out["rtt_ms_median"] <= 2 * delay + 20
sys.exit(0 if ok else 1)
PY
  for side in vehicle topside; do
    kill -USR1 "$(cat "$RUN/tether-$side.pid")"
  done
  sleep 0.3
  pass "tether tool stats: vehicle $(cat "$RUN/tether-vehicle.stats") / topside $(cat "$RUN/tether-topside.stats")"
  # The tool's own counts agree with what the echo saw.
  V_DROPPED=$(awk '{print $4}' "$RUN/tether-vehicle.stats")
  [ $((N - V_DROPPED)) = "$AT_SERVER" ] || fail "vehicle tether dropped $V_DROPPED of $N, server got $AT_SERVER"
  dds_discovery "lossy tether (10 % + 50 ms each way):"
  "$NETNS" unimpair "$ID"
  ! ip netns exec "ut-vehicle-$ID" iptables -S | grep NFQUEUE >/dev/null || fail "NFQUEUE rule left after unimpair"
  start_echo
  OUT=$(client --count 50 --interval-ms 2 --linger-s 0.3)
  stop_echo
  [ "$(echo "$OUT" | json '["received"]')" = 50 ] || fail "not clean after unimpair: $OUT"
  "$PY" -c "import json,sys; sys.exit(0 if json.loads(sys.argv[1])['rtt_ms_median'] < 20 else 1)" "$OUT" \
    || fail "still delayed after unimpair: $OUT"
  pass "unimpair: $OUT"
fi

# --- teardown
TETHER_PIDS=$(cat "$RUN"/tether-*.pid 2>/dev/null || true)
"$NETNS" down "$ID"
AFTER=$(host_state)
[ "$BEFORE" = "$AFTER" ] || fail "host state changed by the test: $(diff <(echo "$BEFORE") <(echo "$AFTER") || true)"
for pid in $TETHER_PIDS; do ! kill -0 "$pid" 2>/dev/null || fail "tether pid $pid still running"; done
[ ! -d "$RUN" ] || fail "run dir $RUN left behind"
pass "teardown: no namespace, veth, rule or process left"

# --- a failing `up` / `impair` removes what it created (ERR trap)
if UT_NETNS_TEST_FAIL_AT=veth "$NETNS" up "$ID" 2>/dev/null; then fail "up did not fail at the test seam"; fi
[ "$(host_state)" = "$BEFORE" ] || fail "a failed up left state behind"
! ip netns list | grep "ut-.*-$ID" >/dev/null || fail "a failed up left a namespace"
if [ -n "$TETHER" ] && [ -x "$TETHER" ]; then
  "$NETNS" up "$ID" >/dev/null
  if UT_NETNS_TEST_FAIL_AT=impair-topside "$NETNS" impair "$ID" --loss 5 --tether "$TETHER" 2>/dev/null; then
    fail "impair did not fail at the test seam"
  fi
  for side in vehicle topside; do
    ! ip netns exec "ut-$side-$ID" iptables -S | grep NFQUEUE >/dev/null || fail "failed impair left a rule in $side"
    [ ! -f "$RUN/tether-$side.pid" ] || fail "failed impair left the $side tether running"
  done
  "$NETNS" down "$ID"
  [ "$(host_state)" = "$BEFORE" ] || fail "state left after the failed impair"
fi
pass "failed up/impair leave nothing behind"
echo "PASS"
