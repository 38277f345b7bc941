#!/usr/bin/env bash
# A tether's own files from the shipped templates: replaces the placeholders
# VEHICLE_TETHER_IP and TOPSIDE_TETHER_IP (where an address stands: before '<' or ':')
# by the two ends' IPv4 addresses and prints the result.
#   fill_addresses.sh VEHICLE_IP TOPSIDE_IP [TEMPLATE...]
# TEMPLATE: default tether.xml next to this script (the DDS participants);
# ../prometheus/split.yml gives the topside Prometheus' scrape config.
#   fill_addresses.sh 192.168.7.2 192.168.7.1 > /etc/undertow/tether.xml
#   fill_addresses.sh 192.168.7.2 192.168.7.1 .../deploy/prometheus/split.yml > /etc/undertow/prometheus.yml
# Exit 2 for an address that is not a dotted IPv4 address, or a missing template.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
usage() { sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
[ $# -ge 2 ] || usage
ipv4() {
  local IFS=. a
  # shellcheck disable=SC2206
  local parts=($1)
  [[ "$1" =~ ^[0-9]+\.[0-9]+\.[0-9]+\.[0-9]+$ ]] || return 1
  for a in "${parts[@]}"; do [ "$a" -le 255 ] || return 1; done
}
ipv4 "$1" || { echo "fill_addresses.sh: vehicle address '$1': expected a dotted IPv4 address" >&2; exit 2; }
ipv4 "$2" || { echo "fill_addresses.sh: topside address '$2': expected a dotted IPv4 address" >&2; exit 2; }
vehicle="$1" topside="$2"
shift 2
[ $# -gt 0 ] || set -- "$here/tether.xml"
for t in "$@"; do
  [ -f "$t" ] || { echo "fill_addresses.sh: template '$t' not found" >&2; exit 2; }
  # Only where an address stands (before '<' in XML, ':port' in YAML), not in the comments.
  sed -e "s/VEHICLE_TETHER_IP\([<:]\)/$vehicle\1/g" -e "s/TOPSIDE_TETHER_IP\([<:]\)/$topside\1/g" "$t"
done
