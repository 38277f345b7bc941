#!/usr/bin/env bash
# Starts the Debian Prometheus server in the background with a deployment's
# scrape config (local.yml by default, split.yml for vehicle/topside), its
# alert rules (alerts.yml) and undertow's console templates (consoles/, with
# console_libraries/undertow.lib and Debian's prom.lib), prints where it
# listens and its PID, and writes the PID to <data dir>/prometheus.pid (stop
# it with: kill "$(cat <that file>)").
#
#   deploy/prometheus/start.sh [--port 9090] [--data out/prometheus] [--config FILE] [--listen 127.0.0.1]
#                              [--vehicle IP]
# --vehicle: the vehicle's tether address for a config that scrapes VEHICLE_TETHER_IP
# (split.yml): the config is run from a copy with that address in the data directory.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
port=9090
listen=127.0.0.1
data=out/prometheus
config="$here/local.yml"
vehicle=""
while [ $# -gt 0 ]; do
  case "$1" in
    --port) port="$2"; shift 2 ;;
    --listen) listen="$2"; shift 2 ;;
    --data) data="$2"; shift 2 ;;
    --config) config="$2"; shift 2 ;;
    --vehicle) vehicle="$2"; shift 2 ;;
    -h|--help) sed -n '2,12p' "$0"; exit 0 ;;
    *) echo "start.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
if ! command -v prometheus >/dev/null; then
  echo "start.sh: prometheus not installed (run scripts/deps)" >&2; exit 1
fi
mkdir -p "$data"
if grep -q 'VEHICLE_TETHER_IP:' "$config"; then
  [ -n "$vehicle" ] || { echo "start.sh: $config scrapes the vehicle at VEHICLE_TETHER_IP: give --vehicle IP (its tether address)" >&2; exit 2; }
  filled="$data/$(basename "$config")"
  "$here/../tether/fill_addresses.sh" "$vehicle" 127.0.0.1 "$config" | sed "s|^  - alerts.yml\$|  - $here/alerts.yml|" > "$filled"
  config="$filled"
fi
promtool check config "$config" >/dev/null
libs="$("$here/console_libraries.sh" "$data/console_libraries")"
prometheus --config.file="$config" --storage.tsdb.path="$data" \
  --web.console.templates="$here/consoles" --web.console.libraries="$libs" \
  --web.listen-address="$listen:$port" --log.level=warn >"$data/prometheus.log" 2>&1 &
pid=$!
echo "$pid" >"$data/prometheus.pid"
for _ in $(seq 1 100); do
  if curl -fsS "http://$listen:$port/-/ready" >/dev/null 2>&1; then
    echo "prometheus: http://$listen:$port (pid $pid, config $config, data $data, log $data/prometheus.log)"
    exit 0
  fi
  if ! kill -0 "$pid" 2>/dev/null; then
    echo "start.sh: prometheus exited; log:" >&2; cat "$data/prometheus.log" >&2; exit 1
  fi
  sleep 0.1
done
echo "start.sh: prometheus not ready after 10 s (pid $pid, log $data/prometheus.log)" >&2
exit 1
