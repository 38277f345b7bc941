#!/usr/bin/env bash
# The per-deployment Prometheus configurations (deploy/prometheus/local.yml,
# split.yml) and their alert rules:
#   - promtool check config accepts each (and the rule file it loads);
#   - no target is scraped twice in a file (every series once), and each
#     service's port of the port plan (9464 gateway .. 9468 supervisor) is
#     scraped exactly once;
#   - split.yml scrapes the gateway at the vehicle's tether address: the
#     placeholder VEHICLE_TETHER_IP of deploy/tether/tether.xml's vehicle
#     participant; filled with the test bench's addresses (fill_addresses.sh)
#     both say 10.213.0.1 and the filled split.yml passes promtool;
#     deploy/vehicle.yaml's metrics_bind_address listens there (0.0.0.0 or
#     that address); the topside on loopback.
#   - every metric name the consoles and alerts.yml use is in the catalog.
#   prometheus_config_test.sh <source dir>
set -euo pipefail
SRC="$1"
P="$SRC/deploy/prometheus"
fail() { echo "FAIL: $*" >&2; exit 1; }
command -v promtool >/dev/null || fail "promtool missing: run scripts/deps (package prometheus)"

targets() { grep -oE '^ *- [0-9A-Z_.]+:[0-9]+' "$1" | sed 's/^ *- //'; }   # an address or a placeholder
for f in local.yml split.yml; do
  promtool check config "$P/$f" || fail "promtool check config $f"
  t=$(targets "$P/$f")
  [ -n "$t" ] || fail "$f: no targets found"
  dup=$(echo "$t" | sort | uniq -d)
  [ -z "$dup" ] || fail "$f: scraped twice: $dup"
  for port in 9464 9465 9466 9467 9468; do
    n=$(echo "$t" | grep -c ":$port\$" || true)
    [ "$n" = 1 ] || fail "$f: port $port scraped $n times (expected once)"
  done
  grep -q '^  - alerts.yml$' "$P/$f" || fail "$f: does not load alerts.yml"
  echo "ok: $f ($(echo "$t" | wc -l) targets, each once)"
done

vehicle_address() {  # the first address of the tether_vehicle participant of a tether file
  sed -n '/profile_name="tether_vehicle"/,/<\/participant>/p' "$1" | grep -oE '<address>[^<]+</address>' | head -1 |
    sed -E 's/<\/?address>//g'
}
vehicle_xml=$(vehicle_address "$SRC/deploy/tether/tether.xml")
[ "$vehicle_xml" = VEHICLE_TETHER_IP ] ||
  fail "deploy/tether/tether.xml's vehicle participant is at '$vehicle_xml', expected the placeholder VEHICLE_TETHER_IP"
gw=$(targets "$P/split.yml" | grep ':9464$')
[ "$gw" = "VEHICLE_TETHER_IP:9464" ] || fail "split.yml scrapes the gateway at '$gw', expected VEHICLE_TETHER_IP:9464"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fill="$SRC/deploy/tether/fill_addresses.sh"
"$fill" 10.213.0.1 10.213.0.2 > "$tmp/tether.xml"
"$fill" 10.213.0.1 10.213.0.2 "$P/split.yml" | sed "s|^  - alerts.yml\$|  - $P/alerts.yml|" > "$tmp/split.yml"
[ "$(vehicle_address "$tmp/tether.xml")" = 10.213.0.1 ] || fail "fill_addresses.sh: the vehicle participant is not at 10.213.0.1"
! grep -qE '(VEHICLE|TOPSIDE)_TETHER_IP[<:]' "$tmp/tether.xml" "$tmp/split.yml" || fail "fill_addresses.sh left a placeholder"
targets "$tmp/split.yml" | grep -x "10.213.0.1:9464" >/dev/null || fail "the filled split.yml does not scrape 10.213.0.1:9464"
promtool check config "$tmp/split.yml" >/dev/null || fail "promtool check config of the filled split.yml"
bind=$(sed -n 's/^metrics_bind_address: *\([0-9.]*\).*/\1/p' "$SRC/deploy/vehicle.yaml")
[ "$bind" = 0.0.0.0 ] || [ "$bind" = "$vehicle_xml" ] ||
  fail "vehicle.yaml binds the gateway's metrics to '$bind': the topside Prometheus cannot reach it over the tether"
! grep -q 'UNDERTOW_METRICS_BIND_ADDRESS: ' "$SRC/deploy/vehicle.yaml" || fail "vehicle.yaml sets UNDERTOW_METRICS_BIND_ADDRESS in env: (it would override the host's)"
for port in 9465 9466 9467 9468; do
  targets "$P/split.yml" | grep -x "127.0.0.1:$port" >/dev/null || fail "split.yml: topside port $port not on loopback"
done
echo "ok: split.yml scrapes the gateway at the vehicle's tether address (VEHICLE_TETHER_IP, filled: 10.213.0.1:9464), vehicle.yaml listens on $bind"

# Every metric the consoles and the alert rules use is in the catalog (no typo
# can pass: a misspelt name would only show "-" or never fire).
known=$(grep -oE '"undertow_[a-z0-9_]+"' "$SRC/common/metrics/src/catalog.cpp" | tr -d '"' | sort -u)
[ -n "$known" ] || fail "no metric names found in common/metrics/src/catalog.cpp"
used=$(cat "$P"/consoles/*.html "$P"/console_libraries/*.lib "$P/alerts.yml" | grep -oE 'undertow_[a-z0-9_]+' |
  sed -E 's/_(bucket|sum|count)$//' | sort -u)
for name in $used; do
  echo "$known" | grep -x "$name" >/dev/null || fail "$name (consoles or alerts.yml) is not in the metrics catalog"
done
echo "ok: $(echo "$used" | wc -l) metric names of the consoles and alerts are in the catalog"
