#!/usr/bin/env bash
# The per-deployment Prometheus configurations (deploy/prometheus/local.yml,
# split.yml) and their alert rules:
#   - promtool check config accepts each (and the rule file it loads);
#   - no target is scraped twice in a file (every series once), and each
#     service's port of the port plan (9464 gateway .. 9468 supervisor) is
#     scraped exactly once;
#   - split.yml scrapes the gateway at the vehicle's tether address, the one
#     of deploy/netns/tether_profiles.xml's vehicle participant and of
#     deploy/vehicle.yaml's UNDERTOW_METRICS_BIND_ADDRESS, and the topside on loopback.
#   - every metric name the consoles and alerts.yml use is in the catalog.
#   prometheus_config_test.sh <source dir>
set -euo pipefail
SRC="$1"
P="$SRC/deploy/prometheus"
fail() { echo "FAIL: $*" >&2; exit 1; }
command -v promtool >/dev/null || fail "promtool missing: run scripts/deps (package prometheus)"

targets() { grep -oE '^ *- [0-9.]+:[0-9]+' "$1" | sed 's/^ *- //'; }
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

vehicle_xml=$(sed -n '/profile_name="tether_vehicle"/,/<\/participant>/p' "$SRC/deploy/netns/tether_profiles.xml" |
  grep -oE '<address>[0-9.]+</address>' | head -1 | sed -E 's/<\/?address>//g')
[ -n "$vehicle_xml" ] || fail "no vehicle address in tether_profiles.xml (profile tether_vehicle)"
bind=$(grep -oE 'UNDERTOW_METRICS_BIND_ADDRESS: "[0-9.]+"' "$SRC/deploy/vehicle.yaml" | grep -oE '[0-9.]+' || true)
[ "$bind" = "$vehicle_xml" ] || fail "vehicle.yaml binds the gateway's metrics to '$bind', the tether's vehicle address is $vehicle_xml"
gw=$(targets "$P/split.yml" | grep ':9464$')
[ "$gw" = "$vehicle_xml:9464" ] || fail "split.yml scrapes the gateway at $gw, expected $vehicle_xml:9464"
for port in 9465 9466 9467 9468; do
  targets "$P/split.yml" | grep -qx "127.0.0.1:$port" || fail "split.yml: topside port $port not on loopback"
done
echo "ok: split.yml scrapes the gateway at the vehicle's tether address $vehicle_xml"

# Every metric the consoles and the alert rules use is in the catalog (no typo
# can pass: a misspelt name would only show "-" or never fire).
known=$(grep -oE '"undertow_[a-z0-9_]+"' "$SRC/common/metrics/src/catalog.cpp" | tr -d '"' | sort -u)
[ -n "$known" ] || fail "no metric names found in common/metrics/src/catalog.cpp"
used=$(cat "$P"/consoles/*.html "$P"/console_libraries/*.lib "$P/alerts.yml" | grep -oE 'undertow_[a-z0-9_]+' |
  sed -E 's/_(bucket|sum|count)$//' | sort -u)
for name in $used; do
  echo "$known" | grep -qx "$name" || fail "$name (consoles or alerts.yml) is not in the metrics catalog"
done
echo "ok: $(echo "$used" | wc -l) metric names of the consoles and alerts are in the catalog"
