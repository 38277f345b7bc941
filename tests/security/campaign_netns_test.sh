#!/usr/bin/env bash
# The campaign split across the two namespaces of deploy/netns (gateway in
# the vehicle namespace, the other four services topside, UDP over the veth
# with the tether participant profile), once with security off and once with
# it on: both complete, and the results are identical (T_opt, ILC curves,
# tracking errors, peak currents in report.json; fast clock, same seed).
# Exit 77 (skip) when not root or `ip netns` is refused.
#
# usage: campaign_netns_test.sh SOURCE_DIR BUILD_DIR PKI_DIR
set -euo pipefail
SRC=$1
BUILD=$2
PKI=$3
SKIP=77
skip() { echo "SKIP: $*"; exit $SKIP; }
fail() { echo "FAIL: $*" >&2; exit 1; }
pass() { echo "ok: $*"; }

[ "$(id -u)" -eq 0 ] || skip "needs root (network namespaces)"
[ -f "$PKI/identity_ca.pem" ] || fail "no test PKI in $PKI (fixture security_pki)"
P="ut-scprobe-$$"
ip netns add "$P" 2>/dev/null || skip "ip netns add not permitted here"
ip netns delete "$P"

ID="c$$"
ID=${ID:0:10}
export UT_NETNS_RUN_DIR=$(mktemp -d /tmp/undertow-sec-campaign.XXXXXX)
NETNS="$SRC/deploy/netns/netns.sh"
RUN="$UT_NETNS_RUN_DIR/$ID"
LAUNCH="$BUILD/services/launcher/undertow_launch"
PIDS=()
cleanup() {
  local rc=$?
  for p in "${PIDS[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  sleep 0.5
  for p in "${PIDS[@]}"; do kill -KILL "$p" 2>/dev/null || true; done
  [ -z "${UT_KEEP_RUN:-}" ] || cp -r "$RUN" "$UT_KEEP_RUN"
  "$NETNS" down "$ID" >/dev/null 2>&1 || true
  rm -rf "$UT_NETNS_RUN_DIR"
  exit $rc
}
trap cleanup EXIT

timeout 30 "$NETNS" up "$ID" >/dev/null
mkdir -p "$RUN"
# Fast DDS drops a whitelisted address whose interface is not up yet: wait for both ends.
for _ in $(seq 1 100); do
  ip -n "ut-vehicle-$ID" -o link show "utv-$ID" | grep LOWER_UP >/dev/null &&
    ip -n "ut-topside-$ID" -o link show "utt-$ID" | grep LOWER_UP >/dev/null && break
  sleep 0.05
done
# maxMessageSize 8192: the security handshake does not fit 1400 B (deploy/security/README.md).
"$NETNS" profile "$ID" | sed 's#<maxMessageSize>1400</maxMessageSize>#<maxMessageSize>8192</maxMessageSize>#' > "$RUN/tether.xml"
export SKIP_DEFAULT_XML_FILE=1 UNDERTOW_METRICS_PORT_BASE=0 UNDERTOW_DDS_PARTICIPANT_FILE="$RUN/tether.xml"

campaign() {  # LABEL DOMAIN [--security-dir DIR]
  local label=$1 domain=$2
  shift 2
  UNDERTOW_DDS_PARTICIPANT_PROFILE=tether_vehicle timeout 150 "$NETNS" exec "$ID" vehicle "$LAUNCH" \
    --profile "$SRC/deploy/local.yaml" --only gateway --domain "$domain" "$@" > "$RUN/$label-vehicle.log" 2>&1 &
  local vehicle=$!
  PIDS+=("$vehicle")
  local t0 t1
  t0=$(date +%s%N)
  UNDERTOW_DDS_PARTICIPANT_PROFILE=tether_topside timeout 150 "$NETNS" exec "$ID" topside "$LAUNCH" \
    --profile "$SRC/deploy/local.yaml" --only synthesis,planner,learning,supervisor --domain "$domain" \
    --out "$RUN/$label" "$@" > "$RUN/$label-topside.log" 2>&1 || { tail -30 "$RUN/$label-topside.log" >&2; fail "$label: campaign failed"; }
  t1=$(date +%s%N)
  kill -TERM "$vehicle"
  wait "$vehicle" || { tail -20 "$RUN/$label-vehicle.log" >&2; fail "$label: the vehicle side did not stop cleanly"; }
  grep -q 'msg="gateway stopping" trials=62' "$RUN/$label-vehicle.log" || fail "$label: the gateway did not run the 62 trials"
  grep -q '"ok": true' "$RUN/$label/report.json" || fail "$label: report not ok"
  WALL=$(grep -o '"campaign_wall_s": [0-9.]*' "$RUN/$label/report.json" | awk '{print $2}')
  RUN_S=$(( (t1 - t0) / 1000000 ))
}
results() { grep -E '"(T_opt_s|T_star_s|ilc_rms_mm|tracking_rms_mm|peak_current_ratio|trials)"' "$1/report.json"; }

campaign plain 163
grep -q 'security=off' "$RUN/plain-vehicle.log" || fail "plain: security not off"
PLAIN_WALL=$WALL PLAIN_RUN=$RUN_S
campaign secure 164 --security-dir "$PKI"
grep -q 'security=on' "$RUN/secure-vehicle.log" || fail "secure: gateway without security"
[ "$(grep -c 'security=on' "$RUN/secure-topside.log")" -eq 4 ] || fail "secure: a topside service without security"
diff <(results "$RUN/plain") <(results "$RUN/secure") || fail "results differ with security on"
pass "split campaign across the namespaces, identical results ($(results "$RUN/secure" | grep T_opt_s | tr -d ' ,')); campaign_wall_s plain $PLAIN_WALL s, secure $WALL s; topside launcher plain $PLAIN_RUN ms, secure $RUN_S ms"
