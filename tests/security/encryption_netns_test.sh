#!/usr/bin/env bash
# Traffic between the two namespaces (deploy/netns) is encrypted with
# DDS-Security: a topside participant (supervisor identity) sends
# CampaignCommands carrying a known note to a vehicle participant (gateway
# identity) over the tether profile; tshark captures the vehicle's veth
# (capture filter: the domain's RTPS ports). Security on: the command arrives
# and the capture holds no byte-exact copy of the note. Security off (same
# exchange): the capture does hold it, so the check can fail.
# Exit 77 (skip) when not root, `ip netns` is refused or tshark is missing.
#
# usage: encryption_netns_test.sh SOURCE_DIR SECURITY_PROBE PKI_DIR QOS_FILE
set -euo pipefail
SRC=$1
PROBE=$2
PKI=$3
QOS=$4
SKIP=77
skip() { echo "SKIP: $*"; exit $SKIP; }
fail() { echo "FAIL: $*" >&2; exit 1; }
pass() { echo "ok: $*"; }

[ "$(id -u)" -eq 0 ] || skip "needs root (network namespaces)"
command -v tshark >/dev/null || skip "tshark missing (scripts/deps installs it)"
[ -x "$PROBE" ] || skip "security_probe not built"
[ -f "$PKI/identity_ca.pem" ] || fail "no test PKI in $PKI (fixture security_pki)"
P="ut-sprobe-$$"
ip netns add "$P" 2>/dev/null || skip "ip netns add not permitted here"
ip netns delete "$P"

ID="s$$"
ID=${ID:0:10}
DOMAIN=160
export UT_NETNS_RUN_DIR=$(mktemp -d /tmp/undertow-sec-netns.XXXXXX)
NETNS="$SRC/deploy/netns/netns.sh"
RUN="$UT_NETNS_RUN_DIR/$ID"
PIDS=()
cleanup() {
  local rc=$?
  for p in "${PIDS[@]}"; do kill -KILL "$p" 2>/dev/null || true; done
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
"$NETNS" profile "$ID" > "$RUN/tether.xml"
# DDS-Security: the authentication handshake (certificate + signed permissions,
# ~4 KB) goes out as one best-effort message that Fast DDS 2.9 does not
# fragment, so the tether participant needs a larger maxMessageSize than the
# profile's 1400 B (see deploy/security/README.md).
sed -i "s#<maxMessageSize>1400</maxMessageSize>#<maxMessageSize>${UT_SEC_MAX_MESSAGE:-8192}</maxMessageSize>#" "$RUN/tether.xml"
BASE=$((7400 + 250 * DOMAIN))
FILTER="udp portrange $BASE-$((BASE + 249))"
export SKIP_DEFAULT_XML_FILE=1

# exchange LABEL NOTE [PKI]: capture while the note goes topside -> vehicle.
# Sets PACKETS (captured) and HITS (datagrams containing the note).
exchange() {
  local label=$1 note=$2 pki=${3:-}
  local pcap="$RUN/$label.pcap"
  local sec_rx=() sec_tx=()
  [ -n "$pki" ] && sec_rx=("$pki" gateway) && sec_tx=("$pki" supervisor)
  : > "$pcap"
  chmod 666 "$pcap"
  "$NETNS" exec "$ID" vehicle tshark -q -i "utv-$ID" -f "$FILTER" -a duration:40 -w "$pcap" \
    > "$RUN/$label.tshark" 2>&1 &
  local tshark_pid=$!
  PIDS+=("$tshark_pid")
  for _ in $(seq 1 200); do grep -q "Capturing on" "$RUN/$label.tshark" && break; sleep 0.05; done
  grep -q "Capturing on" "$RUN/$label.tshark" || { cat "$RUN/$label.tshark" >&2; fail "$label: tshark did not start"; }
  timeout 40 "$NETNS" exec "$ID" vehicle "$PROBE" receive $DOMAIN "$RUN/tether.xml" tether_vehicle "$QOS" \
    "$note" 20 "${sec_rx[@]}" > "$RUN/$label.rx" 2>&1 &
  local rx=$!
  PIDS+=("$rx")
  timeout 40 "$NETNS" exec "$ID" topside "$PROBE" send $DOMAIN "$RUN/tether.xml" tether_topside "$QOS" \
    "$note" 6 "${sec_tx[@]}" > "$RUN/$label.tx" 2>&1 || { cat "$RUN/$label.tx" "$RUN/$label.rx" >&2; fail "$label: sender matched no reader"; }
  wait "$rx" || { cat "$RUN/$label.rx" >&2; fail "$label: the vehicle did not receive the command"; }
  grep -q "received note=$note" "$RUN/$label.rx" || fail "$label: wrong note received"
  sleep 0.3
  kill -INT "$tshark_pid" 2>/dev/null || true
  wait "$tshark_pid" || true
  PACKETS=$(tshark -r "$pcap" 2>/dev/null | wc -l)
  HITS=$( { grep -a -o -F "$note" "$pcap" || true; } | wc -l)  # byte-exact occurrences
}

NOTE_ON="undertow-secret-note-$$-on"
exchange secure "$NOTE_ON" "$PKI"
[ "$PACKETS" -gt 20 ] || fail "secure: only $PACKETS packets captured on utv-$ID"
[ "$HITS" -eq 0 ] || fail "secure: the note is readable in $HITS captured datagrams"
pass "security on: command delivered across the namespaces, $PACKETS packets captured ($FILTER), note never in plaintext"

NOTE_OFF="undertow-secret-note-$$-off"
exchange plain "$NOTE_OFF"
[ "$PACKETS" -gt 20 ] || fail "plain: only $PACKETS packets captured"
[ "$HITS" -gt 0 ] || fail "plain: the note is not in the capture: the capture check cannot see plaintext"
pass "security off (control): note in plaintext in the capture ($HITS hits, $PACKETS packets)"
