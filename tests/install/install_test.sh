#!/usr/bin/env bash
# The installed undertow runs a campaign, and the Debian package holds it.
#   install_test.sh <build dir> <DDS domain>
# 1. `cmake --install <build> --prefix $tmp`: the layout of cmake/UndertowInstall.cmake
#    (launcher, CLI, services under libexec/undertow, configs, profiles, QoS file,
#    PKI helper, the unit with UNDERTOW_PREFIX=$tmp).
# 2. A short fast-mode campaign (the shipped paper.yaml with 4 ILC trials per
#    motion) from the installed tree alone: the installed launcher with the
#    installed deploy/local.yaml, run from a directory outside the source and
#    build trees; every service is started from $tmp/libexec and reads its
#    config from $tmp/share; exit 0 and a report.
# 3. `cpack -G DEB`: the package's file list (dpkg-deb -c) has the binaries,
#    the services, the unit and the configs under /usr, and the unit says /usr;
#    unpacked (dpkg-deb -x into $tmp/root), its files run a campaign of 2 ILC
#    trials per motion the same way.
set -euo pipefail
BUILD="$(realpath "$1")"
DOMAIN="$2"
fail() { echo "FAIL: $*" >&2; exit 1; }
tmp="$(mktemp -d "${TMPDIR:-/tmp}/undertow-install-XXXXXX")"
trap 'rm -rf "$tmp"' EXIT
P="$tmp/prefix"

cmake --install "$BUILD" --prefix "$P" >"$tmp/install.log" 2>&1 || { cat "$tmp/install.log"; fail "cmake --install"; }
for f in bin/undertow_launch bin/undertow bin/undertow_pipeline \
         libexec/undertow/gateway/undertow_gateway libexec/undertow/gateway/undertow_gateway_bpl \
         libexec/undertow/learning/undertow_learning libexec/undertow/synthesis/undertow_synthesis \
         libexec/undertow/planner/undertow_planner libexec/undertow/supervisor/undertow_supervisor \
         libexec/undertow/supervisor/undertow_supervisor_truth libexec/undertow/operator/undertow_operator \
         share/undertow/deploy/security/make_pki.sh; do
  [ -x "$P/$f" ] || fail "not installed (executable): $f"
done
for f in share/undertow/deploy/local.yaml share/undertow/deploy/vehicle.yaml share/undertow/deploy/topside.yaml \
         share/undertow/config/dds/undertow_qos.xml share/undertow/config/services/operator.yaml \
         share/undertow/config/campaign/paper.yaml lib/systemd/system/undertow@.service \
         lib/systemd/system/undertow-estop-agent.service; do
  [ -f "$P/$f" ] || fail "not installed: $f"
done
for unit in undertow@.service undertow-estop-agent.service; do
  grep -qx "Environment=UNDERTOW_PREFIX=$P" "$P/lib/systemd/system/$unit" ||
    fail "the installed $unit does not name the prefix $P"
done
echo "ok: installed into $P"
# The CLI's entry runs its body from libexec, which finds the installed operator.yaml.
out=$(cd "$tmp" && "$P/bin/undertow" --domain "$DOMAIN" --timeout 0.3 status 2>&1) ||
  fail "the installed undertow status failed: $out"
grep -q "^domain $DOMAIN: " <<<"$out" || fail "the installed undertow status printed: $out"

# campaign <prefix> <ILC trials per motion> <name>: a short campaign from the
# tree under <prefix> alone (a variant of its paper.yaml next to it: extends:
# needs the same directory), run from a directory outside the source and build trees.
campaign() {
  local prefix="$1" iterations="$2" name="$3" rc=0 trials started outside
  printf 'extends: paper.yaml\ncampaign:\n  learning:\n    iterations: %s\n    average_last: 2\n' "$iterations" \
    > "$prefix/share/undertow/config/campaign/install_test.yaml"
  mkdir "$tmp/work_$name"
  (cd "$tmp/work_$name" &&
    timeout 120 "$prefix/bin/undertow_launch" --profile "$prefix/share/undertow/deploy/local.yaml" --domain "$DOMAIN" \
      --campaign "$prefix/share/undertow/config/campaign/install_test.yaml" --out out --metrics-port-base 0 \
      >"$tmp/launch_$name.log" 2>&1) || rc=$?
  [ "$rc" = 0 ] || { tail -40 "$tmp/launch_$name.log"; fail "$name: the installed launcher exited $rc"; }
  local report="$tmp/work_$name/out/report.json"
  [ -s "$report" ] || fail "$name: no report.json"
  grep -q '"T_opt_s"' "$report" || fail "$name: report.json has no T_opt_s"
  trials=$(grep -oE '"trials": [0-9]+' "$report" | head -1 | grep -oE '[0-9]+' || true)
  [ "$trials" = $((4 * iterations + 2)) ] || fail "$name: $trials trials, expected $((4 * iterations + 2))"
  started=$(grep -c 'msg="service started"' "$tmp/launch_$name.log" || true)
  [ "$started" = 5 ] || fail "$name: $started services started, expected 5"
  outside=$(grep 'msg="service started"' "$tmp/launch_$name.log" | grep -v "exe=$prefix/libexec/undertow/" || true)
  [ -z "$outside" ] || fail "$name: a service not started from the install: $outside"
  outside=$(grep 'msg="service started"' "$tmp/launch_$name.log" | grep -v "config=$prefix/share/undertow/config/services/" || true)
  [ -z "$outside" ] || fail "$name: a service config not from the install: $outside"
  echo "ok: campaign from $name: exit 0, report.json, $trials trials, 5 services from $prefix/libexec/undertow"
}
campaign "$P" 4 "cmake --install"

# The Debian package.
cd "$BUILD"
start=$(date +%s.%N)
cpack -G DEB -B "$tmp/pkg" >"$tmp/cpack.log" 2>&1 || { cat "$tmp/cpack.log"; fail "cpack -G DEB"; }
deb=$(ls "$tmp"/pkg/undertow_*.deb 2>/dev/null | head -1)
[ -n "$deb" ] || fail "cpack made no undertow_*.deb"
echo "figure: cpack -G DEB $(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN{printf "%.1f", b - a}') s"
dpkg-deb -c "$deb" | awk '{print $NF}' | sed 's|^\./|/|' > "$tmp/files"
for f in /usr/bin/undertow_launch /usr/bin/undertow /usr/libexec/undertow/operator/undertow_operator /usr/libexec/undertow/gateway/undertow_gateway \
         /usr/libexec/undertow/supervisor/undertow_supervisor /usr/libexec/undertow/supervisor/undertow_supervisor_truth \
         /usr/lib/systemd/system/undertow@.service /usr/lib/systemd/system/undertow-estop-agent.service \
         /usr/share/undertow/deploy/vehicle.yaml \
         /usr/share/undertow/deploy/security/make_pki.sh /usr/share/undertow/config/dds/undertow_qos.xml; do
  grep -qx "$f" "$tmp/files" || fail "the package does not hold $f"
done
dpkg-deb -f "$deb" Depends | grep libfastrtps >/dev/null || fail "the package does not depend on libfastrtps: $(dpkg-deb -f "$deb" Depends)"
mkdir "$tmp/root"
dpkg-deb -x "$deb" "$tmp/root"
grep -qx "Environment=UNDERTOW_PREFIX=/usr" "$tmp/root/usr/lib/systemd/system/undertow@.service" ||
  fail "the packaged unit does not say UNDERTOW_PREFIX=/usr"
echo "ok: $(basename "$deb"): $(wc -l < "$tmp/files") entries, binaries, services, unit and configs under /usr"
# The package's own files run the campaign too (unpacked, not installed: /usr stays untouched).
campaign "$tmp/root/usr" 2 "the package"
