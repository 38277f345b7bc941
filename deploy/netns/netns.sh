#!/usr/bin/env bash
# Two hosts on one machine: network namespaces ut-vehicle-<id> and ut-topside-<id>
# joined by a veth pair that exists only inside them (the host namespace never
# sees the link or its addresses, so nothing can be routed anywhere else).
#
#   netns.sh up <id> [--subnet N] [--allow-multicast]
#       create both namespaces, veth utv-<id> (vehicle, 10.213.N.1/30) <->
#       utt-<id> (topside, 10.213.N.2/30), loopback up in each, and iptables
#       rules in each namespace dropping multicast (224.0.0.0/4) in and out so
#       that nothing can rely on multicast discovery. N defaults to a hash of id.
#       On any failure everything created so far is removed.
#   netns.sh impair <id> [--loss PCT] [--delay-ms MS] [--seed S] [--tether PATH]
#       start undertow_tether in each namespace (queue 10 vehicle, 11 topside;
#       seeds S and S+1) and queue that namespace's outgoing veth traffic to it:
#       each direction loses PCT % and is delayed MS.
#   netns.sh unimpair <id>   remove the NFQUEUE rules, stop the tether tools
#   netns.sh cut <id>        tether cut: both veth ends down
#   netns.sh restore <id>    both veth ends up again
#   netns.sh down <id>       stop what runs in the namespaces, delete them (with
#                            the veth and every rule in them), remove the run
#                            dir. Idempotent; exits 0 when nothing is left.
#   netns.sh addr <id> vehicle|topside     print that side's address
#   netns.sh exec <id> vehicle|topside CMD...   run CMD in that namespace
#   netns.sh profile <id>    print deploy/tether/tether.xml (Fast DDS) with the
#                            addresses of this id's subnet
#
# id: 1..10 characters of [a-z0-9] (veth names are limited to 15 characters).
# Run state (tether pids, logs, stats): ${UT_NETNS_RUN_DIR:-/run/undertow-netns}/<id>.
# Needs root (or CAP_NET_ADMIN + CAP_SYS_ADMIN), iproute2 and iptables.
set -Eeuo pipefail

die() { echo "netns.sh: $*" >&2; exit 1; }

[ $# -ge 2 ] || die "usage: netns.sh up|impair|unimpair|cut|restore|down|addr|exec <id> [...]"
CMD=$1
ID=$2
shift 2
[[ "$ID" =~ ^[a-z0-9]{1,10}$ ]] || die "id '$ID' must be 1..10 characters of [a-z0-9]"

NS_V="ut-vehicle-$ID"
NS_T="ut-topside-$ID"
VETH_V="utv-$ID"
VETH_T="utt-$ID"
RUN_DIR="${UT_NETNS_RUN_DIR:-/run/undertow-netns}/$ID"
QUEUE_V=10
QUEUE_T=11

ns_exists() { ip netns list 2>/dev/null | awk '{print $1}' | grep -qx "$1"; }
ns_of() { case "$1" in vehicle) echo "$NS_V" ;; topside) echo "$NS_T" ;; *) die "side must be vehicle or topside, got '$1'" ;; esac; }
veth_of() { case "$1" in vehicle) echo "$VETH_V" ;; topside) echo "$VETH_T" ;; esac; }

subnet_of_id() {
  if [ -f "$RUN_DIR/subnet" ]; then cat "$RUN_DIR/subnet"; return; fi
  echo $(( $(printf '%s' "$ID" | cksum | cut -d' ' -f1) % 256 ))
}
addr_of() {
  local n; n=$(subnet_of_id)
  case "$1" in vehicle) echo "10.213.$n.1" ;; topside) echo "10.213.$n.2" ;; *) die "side must be vehicle or topside" ;; esac
}

stop_pid() {  # stop one process we started, by its id
  local pid=$1
  [ -n "$pid" ] || return 0
  kill -TERM "$pid" 2>/dev/null || return 0
  for _ in $(seq 1 50); do kill -0 "$pid" 2>/dev/null || return 0; sleep 0.05; done
  kill -KILL "$pid" 2>/dev/null || true
}

stop_tethers() {
  local side ns veth q pidfile
  for side in vehicle topside; do
    ns=$(ns_of $side); veth=$(veth_of $side)
    if [ $side = vehicle ]; then q=$QUEUE_V; else q=$QUEUE_T; fi
    if ns_exists "$ns"; then
      while ip netns exec "$ns" iptables -D OUTPUT -o "$veth" -j NFQUEUE --queue-num $q 2>/dev/null; do :; done
    fi
    pidfile="$RUN_DIR/tether-$side.pid"
    if [ -f "$pidfile" ]; then stop_pid "$(cat "$pidfile")"; rm -f "$pidfile"; fi
  done
}

teardown() {
  stop_tethers || true
  local ns pid
  for ns in "$NS_V" "$NS_T"; do
    if ns_exists "$ns"; then
      for pid in $(ip netns pids "$ns" 2>/dev/null); do stop_pid "$pid"; done
      ip netns delete "$ns" 2>/dev/null || true
    fi
  done
  rm -rf "$RUN_DIR"
  # A veth whose peer was moved nowhere cannot remain: both ends lived inside
  # the deleted namespaces. Report anything that did remain.
  local left=""
  ns_exists "$NS_V" && left+=" $NS_V"
  ns_exists "$NS_T" && left+=" $NS_T"
  ip link show "$VETH_V" >/dev/null 2>&1 && left+=" $VETH_V"
  ip link show "$VETH_T" >/dev/null 2>&1 && left+=" $VETH_T"
  [ -z "$left" ] || die "teardown left:$left"
}

# Both veth ends report carrier (LOWER_UP). Fast DDS builds its transports from
# the interfaces that are running when a participant starts: a service started
# on a link that is still coming up binds nothing and never discovers anyone.
wait_link_up() {
  local _
  for _ in $(seq 1 100); do
    if ip -n "$NS_V" link show "$VETH_V" | grep -q LOWER_UP && ip -n "$NS_T" link show "$VETH_T" | grep -q LOWER_UP; then
      return 0
    fi
    sleep 0.05
  done
  die "veth $VETH_V <-> $VETH_T did not come up within 5 s"
}

cmd_up() {
  local subnet="" block_multicast=1
  while [ $# -gt 0 ]; do
    case "$1" in
      --subnet) subnet=$2; shift 2 ;;
      --allow-multicast) block_multicast=0; shift ;;
      *) die "up: unknown option $1" ;;
    esac
  done
  if ns_exists "$NS_V" || ns_exists "$NS_T"; then die "namespaces for '$ID' already exist (netns.sh down $ID)"; fi
  [ -z "$subnet" ] || { [[ "$subnet" =~ ^[0-9]+$ ]] && [ "$subnet" -le 255 ]; } || die "--subnet must be 0..255"
  trap 'echo "netns.sh: up $ID failed, removing what was created" >&2; teardown || true' ERR
  mkdir -p "$RUN_DIR"
  [ -z "$subnet" ] && subnet=$(subnet_of_id)
  echo "$subnet" > "$RUN_DIR/subnet"
  ip netns add "$NS_V"
  ip netns add "$NS_T"
  # Created inside the vehicle namespace with its peer directly in the topside
  # one: the link never exists in the host namespace.
  ip -n "$NS_V" link add "$VETH_V" type veth peer name "$VETH_T" netns "$NS_T"
  ip netns exec "$NS_V" sysctl -qw "net.ipv6.conf.$VETH_V.disable_ipv6=1"
  ip netns exec "$NS_T" sysctl -qw "net.ipv6.conf.$VETH_T.disable_ipv6=1"
  [ "${UT_NETNS_TEST_FAIL_AT:-}" != veth ] || false  # test seam: fail half-way
  ip -n "$NS_V" addr add "$(addr_of vehicle)/30" dev "$VETH_V"
  ip -n "$NS_T" addr add "$(addr_of topside)/30" dev "$VETH_T"
  local ns
  for ns in "$NS_V" "$NS_T"; do
    # IPv4 only: no IPv6 link-local chatter (router solicitations, MLD) on the tether.
    ip netns exec "$ns" sysctl -qw net.ipv6.conf.all.disable_ipv6=1 net.ipv6.conf.default.disable_ipv6=1
    ip -n "$ns" link set lo up
  done
  ip -n "$NS_V" link set "$VETH_V" up
  ip -n "$NS_T" link set "$VETH_T" up
  wait_link_up
  if [ $block_multicast = 1 ]; then
    for ns in "$NS_V" "$NS_T"; do
      ip netns exec "$ns" iptables -A OUTPUT -d 224.0.0.0/4 -j DROP
      ip netns exec "$ns" iptables -A INPUT -d 224.0.0.0/4 -j DROP
    done
  fi
  trap - ERR
  echo "netns.sh: $NS_V ($(addr_of vehicle)) <-> $NS_T ($(addr_of topside)) up"
}

cmd_impair() {
  local loss=0 delay=0 seed=1 tether=${UNDERTOW_TETHER:-}
  while [ $# -gt 0 ]; do
    case "$1" in
      --loss) loss=$2; shift 2 ;;
      --delay-ms) delay=$2; shift 2 ;;
      --seed) seed=$2; shift 2 ;;
      --tether) tether=$2; shift 2 ;;
      *) die "impair: unknown option $1" ;;
    esac
  done
  [[ "$seed" =~ ^[0-9]+$ ]] || die "--seed must be a non-negative integer"
  if [ -z "$tether" ]; then tether=$(command -v undertow_tether || true); fi
  [ -n "$tether" ] && [ -x "$tether" ] || die "undertow_tether not found (--tether PATH or UNDERTOW_TETHER)"
  ns_exists "$NS_V" && ns_exists "$NS_T" || die "namespaces for '$ID' are not up"
  [ ! -f "$RUN_DIR/tether-vehicle.pid" ] && [ ! -f "$RUN_DIR/tether-topside.pid" ] || die "already impaired (unimpair first)"
  trap 'echo "netns.sh: impair $ID failed, removing the impairment" >&2; stop_tethers || true' ERR
  local side ns veth q s ready
  for side in vehicle topside; do
    ns=$(ns_of $side); veth=$(veth_of $side)
    if [ $side = vehicle ]; then q=$QUEUE_V; s=$seed; else q=$QUEUE_T; s=$((seed + 1)); fi
    ready="$RUN_DIR/tether-$side.ready"
    rm -f "$ready"
    ip netns exec "$ns" "$tether" --queue $q --loss "$loss" --delay-ms "$delay" --seed $s \
      --ready-file "$ready" --stats-file "$RUN_DIR/tether-$side.stats" \
      </dev/null >"$RUN_DIR/tether-$side.log" 2>&1 &
    echo $! > "$RUN_DIR/tether-$side.pid"
    for _ in $(seq 1 100); do [ -s "$ready" ] && break; sleep 0.05; done
    [ -s "$ready" ] || { cat "$RUN_DIR/tether-$side.log" >&2; false; }
    ip netns exec "$ns" iptables -A OUTPUT -o "$veth" -j NFQUEUE --queue-num $q
    [ "${UT_NETNS_TEST_FAIL_AT:-}" != "impair-$side" ] || false  # test seam
  done
  trap - ERR
  echo "netns.sh: tether $ID impaired: loss $loss %, delay $delay ms each way, seed $seed"
}

case "$CMD" in
  up) cmd_up "$@" ;;
  impair) cmd_impair "$@" ;;
  unimpair) stop_tethers ;;
  cut)
    ip -n "$NS_V" link set "$VETH_V" down
    ip -n "$NS_T" link set "$VETH_T" down ;;
  restore)
    ip -n "$NS_V" link set "$VETH_V" up
    ip -n "$NS_T" link set "$VETH_T" up
    wait_link_up ;;
  down) teardown ;;
  profile)
    here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
    "$here/../tether/fill_addresses.sh" "$(addr_of vehicle)" "$(addr_of topside)" ;;
  addr) [ $# -eq 1 ] || die "addr <id> vehicle|topside"; addr_of "$1" ;;
  exec)
    [ $# -ge 2 ] || die "exec <id> vehicle|topside CMD..."
    ns=$(ns_of "$1"); shift
    exec ip netns exec "$ns" "$@" ;;
  *) die "unknown command '$CMD'" ;;
esac
