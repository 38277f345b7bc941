#!/usr/bin/env bash
# The dashboard without Grafana, in a real browser: Prometheus' console
# templates (deploy/prometheus/consoles, served by the Debian prometheus
# started through deploy/prometheus/start.sh) rendered by headless Debian
# chromium during and after a short real-time campaign of the five services.
#
#   console_browser_test.sh <source dir> <launcher> <artifact dir>
#
# - five consecutive free loopback ports B..B+4 for the services
#   (undertow_launch --metrics-port-base B), one for Prometheus; DDS domain
#   210 + pid % 10 (210..219: clear of the DDS tests 110..149, security
#   150..169, resume 170..179, tether 180..189, prometheus_campaign_test
#   190..199, bench_dds 200);
# - the campaign: config/campaign/paper.yaml shortened to 1 ILC iteration
#   per motion on a realtime-clock gateway: 4 ILC trials + FF+FB + FB only in
#   ~17 s of wall time, so the "during" page is taken mid-learning and the
#   control-period histogram holds real periods;
# - during (stage learning): /consoles/undertow.html has every panel, the
#   stage is a campaign stage and the progress, latest ILC errors, per-joint
#   figures are numbers; after (supervisor lingering): T_opt, T*, their ratio,
#   tracking FF+FB / FB only equal out/report.json's, the control-period p99
#   is inside the buckets (< 10 s) and the ratios are numbers; the campaigns
#   page lists the campaign with ok = 1; /consoles/index.html lists the
#   deployment (those two: Prometheus' HTML, no script on them). Screenshots
#   during.png / after.png go to <artifact dir>. chromium runs without network
#   but loopback (no DNS, no background services), a fresh profile each run.
# Everything started here is stopped by its PID (trap), the work dir removed.
set -euo pipefail
SRC="$1"; LAUNCH="$2"; ART="$3"
fail() { echo "FAIL: $*" >&2; exit 1; }
CHROMIUM=$(command -v chromium || true)
[ -n "$CHROMIUM" ] || fail "chromium missing: run scripts/deps (Debian package chromium)"
command -v prometheus >/dev/null || fail "prometheus missing: run scripts/deps"
PY=/usr/bin/python3
WORK=$(mktemp -d /tmp/undertow_console_XXXXXX)
mkdir -p "$ART"
PIDS=()
cleanup() {
  local pid
  for pid in "${PIDS[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${PIDS[@]}"; do
    for _ in $(seq 1 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.05; done
    kill -KILL "$pid" 2>/dev/null || true
  done
  if [ -f "$WORK/prom/prometheus.pid" ]; then kill -TERM "$(cat "$WORK/prom/prometheus.pid")" 2>/dev/null || true; fi
  if [ "${UNDERTOW_KEEP_WORK:-0}" = 1 ]; then echo "work dir kept: $WORK"; else rm -rf "$WORK"; fi
}
trap cleanup EXIT
T0=$(date +%s.%N)
elapsed() { "$PY" -c "import sys; print(f'{float(sys.argv[1]) - float(sys.argv[2]):.1f}')" "$(date +%s.%N)" "$T0"; }

port_free() { ! (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }
BASE=""
for _ in $(seq 1 200); do
  b=$(( 20000 + RANDOM % 12000 ))
  ok=1; for i in 0 1 2 3 4 5; do port_free $((b + i)) || { ok=0; break; }; done
  if [ $ok = 1 ]; then BASE=$b; break; fi
done
[ -n "$BASE" ] || fail "no 6 consecutive free loopback ports"
PROM_PORT=$((BASE + 5))
DOMAIN=$((210 + $$ % 10))

# Configs: the shipped ones, pointed at this run's ports and files.
CFG="$WORK/config"
cp -r "$SRC/config" "$CFG"   # a copy: its relative paths stay valid
sed -i -e 's/^  clock: fast/  clock: realtime/' "$CFG/gateway/gateway.yaml"
sed -i -e 's/^    iterations: 15/    iterations: 1/' -e 's/^    average_last: 5/    average_last: 1/' "$CFG/campaign/paper.yaml"
grep -q 'clock: realtime' "$CFG/gateway/gateway.yaml" || fail "could not make a realtime gateway config"
grep -q 'iterations: 1' "$CFG/campaign/paper.yaml" || fail "could not shorten the campaign"
sed -e "s|\.\./config/services/|$CFG/services/|" "$SRC/deploy/local.yaml" > "$WORK/local.yaml"
sed -e "s|127.0.0.1:9464|127.0.0.1:$BASE|; s|127.0.0.1:9465|127.0.0.1:$((BASE + 1))|; s|127.0.0.1:9466|127.0.0.1:$((BASE + 2))|" \
    -e "s|127.0.0.1:9467|127.0.0.1:$((BASE + 3))|; s|127.0.0.1:9468|127.0.0.1:$((BASE + 4))|" \
    -e "s|^  - alerts.yml|  - $SRC/deploy/prometheus/alerts.yml|" \
    "$SRC/deploy/prometheus/local.yml" > "$WORK/prometheus.yml"
grep -q "127.0.0.1:$((BASE + 4))" "$WORK/prometheus.yml" || fail "could not point prometheus.yml at the test ports"

"$SRC/deploy/prometheus/start.sh" --config "$WORK/prometheus.yml" --port "$PROM_PORT" --data "$WORK/prom"
api() { curl -fsS --get "http://127.0.0.1:$PROM_PORT/api/v1/query" --data-urlencode "query=$1"; }
has_data() { api "$1" | "$PY" -c "import json,sys; r=json.load(sys.stdin)['data']['result']; sys.exit(0 if r else 1)"; }

export UNDERTOW_CAMPAIGN_CONFIG="$CFG/campaign/paper.yaml"
common=(--profile "$WORK/local.yaml" --campaign "$CFG/campaign/paper.yaml" --out "$WORK/out"
        --domain "$DOMAIN" --metrics-port-base "$BASE")
"$LAUNCH" "${common[@]}" --only gateway,learning,synthesis,planner > "$WORK/workers.log" 2>&1 &
PIDS+=($!)
for _ in $(seq 1 100); do has_data "count(up{job=\"undertow-local\",instance!=\"127.0.0.1:$((BASE + 4))\"} == 1) == 4" && break; sleep 0.2; done
has_data "count(up{job=\"undertow-local\",instance!=\"127.0.0.1:$((BASE + 4))\"} == 1) == 4" || { tail -20 "$WORK/workers.log"; fail "worker services not scraped"; }
"$LAUNCH" "${common[@]}" --only supervisor --linger 30 > "$WORK/supervisor.log" 2>&1 &
PIDS+=($!)
echo "services up, campaign started after $(elapsed) s (ports $BASE..$((BASE + 4)), prometheus $PROM_PORT, domain $DOMAIN)"

browse() {  # browse URL NAME: DOM to $WORK/NAME.html and screenshot $ART/NAME.png, one chromium run
  # No network but loopback: no DNS (host resolver rules), no background
  # services; a fresh profile each time.
  local flags=(--headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking
               --disable-component-update --disable-sync --disable-extensions --disable-default-apps --no-pings
               --disable-domain-reliability --dns-prefetch-disable --disable-features=DnsOverHttps,MediaRouter,Translate
               "--host-resolver-rules=MAP * ~NOTFOUND , EXCLUDE 127.0.0.1" --hide-scrollbars --window-size=1400,2600
               --virtual-time-budget=2000)
  rm -rf "$WORK/chrome"
  "$CHROMIUM" "${flags[@]}" --user-data-dir="$WORK/chrome" --screenshot="$ART/$2.png" --dump-dom "$1" \
    > "$WORK/$2.html" 2> "$WORK/$2.chrome.log" || { tail -5 "$WORK/$2.chrome.log"; fail "chromium $1"; }
  grep -q 'data-figure' "$WORK/$2.html" || { head -c 2000 "$WORK/$2.html"; fail "$1: no figures in the page"; }
}
URL="http://127.0.0.1:$PROM_PORT/consoles/undertow.html?deployment=local&range=5m"

# During: once at least 2 ILC trials are in, while the campaign is still learning.
for _ in $(seq 1 150); do
  has_data 'sum(undertow_learning_iteration{job="undertow-local"}) >= 1 and on() undertow_supervisor_campaign_state{state="learning"} == 1' && break
  sleep 0.2
done
has_data 'undertow_supervisor_campaign_state{state="learning"} == 1' || { tail -20 "$WORK/supervisor.log"; fail "campaign not in its learning stage"; }
browse "$URL" during
echo "during page taken after $(elapsed) s"

# After: the report is written; the supervisor lingers, its figures scraped.
for _ in $(seq 1 300); do
  [ -f "$WORK/out/report.json" ] && has_data 'undertow_supervisor_campaign_figure{figure="ok"}' && break
  sleep 0.2
done
[ -f "$WORK/out/report.json" ] || { tail -30 "$WORK/supervisor.log"; fail "campaign did not finish"; }
has_data 'undertow_supervisor_campaign_figure{figure="ok"}' || fail "campaign figures not scraped"
sleep 1.5  # one more scrape of the gateway's last trial
browse "$URL" after
# The other two pages are rendered by Prometheus alone (no script): their HTML suffices.
curl -fsS "http://127.0.0.1:$PROM_PORT/consoles/undertow-campaigns.html?deployment=local" > "$WORK/campaigns.html"
curl -fsS "http://127.0.0.1:$PROM_PORT/consoles/index.html" > "$WORK/index.html"
echo "after pages taken after $(elapsed) s"

"$PY" - "$WORK" "$ART" <<'PYEOF'
import html.parser, json, math, struct, sys
work, art = sys.argv[1], sys.argv[2]

class Page(html.parser.HTMLParser):
    def __init__(self, text):
        super().__init__()
        self.ids, self.figures, self.curves, self._fig, self._curve = set(), {}, {}, None, None
        self.feed(text)
    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a: self.ids.add(a["id"])
        if "data-figure" in a:
            self._fig = a["data-figure"]; self.figures.setdefault(self._fig, "")
        if "data-motion" in a:
            self._curve = a["data-motion"]; self.curves[self._curve] = 0
        elif self._curve is not None and tag == "div":
            self.curves[self._curve] += 1
    def handle_endtag(self, tag):
        if tag == "span": self._fig = None
        if tag == "td": self._curve = None
    def handle_data(self, data):
        if self._fig is not None: self.figures[self._fig] += data.strip()

errors = []
def check(cond, what):
    if not cond: errors.append(what)
def number(page, name, where):
    text = page.figures.get(name)
    try:
        v = float(text)
        check(math.isfinite(v), f"{where}: {name} = {text}")
        return v
    except (TypeError, ValueError):
        errors.append(f"{where}: figure {name} is {text!r}, not a number")
        return math.nan
def png_size(path):
    with open(path, "rb") as f: head = f.read(24)
    check(head[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG")
    return struct.unpack(">II", head[16:24])

panels = ["ut-stage", "ut-learning", "ut-topt", "ut-tracking", "ut-currents", "ut-loop"]
stages = {"wait_services", "learning", "signature", "plan", "execute", "report", "done"}
during = Page(open(f"{work}/during.html").read())
after = Page(open(f"{work}/after.html").read())
for name, page in (("during", during), ("after", after)):
    for p in panels: check(p in page.ids, f"{name}: panel #{p} missing")
    for j in "123":
        for f in ("joint_position_rad_", "joint_current_a_", "peak_current_ratio_", "saturated_samples_", "limit_margin_a_"):
            number(page, f + j, name)
    for m in "1234": number(page, "ilc_iteration_" + m, name)
    check(page.figures.get("stage") in stages, f"{name}: stage {page.figures.get('stage')!r}")
check(during.figures.get("stage") == "learning", f"during: stage {during.figures.get('stage')!r}, expected learning")
done, planned = number(during, "ilc_trials_done", "during"), number(during, "ilc_trials_planned", "during")
check(planned == 4 and 1 <= done < 4, f"during: ILC trials {done} / {planned}, expected 1..3 / 4")
number(during, "ilc_latest_mm_1", "during")
check(during.curves.get("1", 0) >= 1, f"during: learning curve of r1 has {during.curves.get('1', 0)} bars")

report = json.load(open(f"{work}/out/report.json"))
check(after.figures.get("stage") == "done", f"after: stage {after.figures.get('stage')!r}")
check(number(after, "ilc_trials_done", "after") == 4, "after: 4 ILC trials")
for m in "1234": check(after.curves.get(m) == 1, f"after: learning curve r{m} has {after.curves.get(m)} bars, expected 1")
for fig, key, digits in (("t_opt_s", "T_opt_s", 4), ("t_star_s", "T_star_s", 4), ("t_base_s", "T_base_s", 3),
                         ("t_opt_over_t_star", "T_opt_over_T_star", 3)):
    v = number(after, fig, "after")
    check(abs(v - round(report[key], digits)) < 0.6 * 10 ** -digits, f"after: {fig} {v} != report.json {key} {report[key]}")
for fig, key in (("tracking_ff_fb_mm", "ff_fb"), ("tracking_fb_only_mm", "fb_only")):
    v = number(after, fig, "after")
    check(abs(v - report["tracking_rms_mm"][key]) <= 0.0051 * report["tracking_rms_mm"][key],
          f"after: {fig} {v} != report.json {report['tracking_rms_mm'][key]}")
for j in "123":
    v = number(after, "plan_peak_ratio_" + j, "after")
    check(abs(v - report["peak_current_ratio"][int(j) - 1]) < 6e-4, f"after: plan_peak_ratio_{j} {v} vs {report['peak_current_ratio']}")
    number(after, "applied_ff_fb_ratio_" + j, "after")
p50, p99 = number(after, "period_p50_ms", "after"), number(after, "period_p99_ms", "after")
check(0.1 <= p50 <= 10000 and p50 <= p99 < 10000, f"after: control period p50 {p50} ms, p99 {p99} ms: not inside 0.1 ms .. 10 s")
check(number(after, "stage_total_s", "after") > 0, "after: stage total")
number(after, "stage_learning_s", "after"); number(after, "trial_p99_s", "after"); number(after, "condition_number", "after")
campaigns = Page(open(f"{work}/campaigns.html").read())
check(campaigns.figures.get("ok") == "1", f"campaigns page: ok = {campaigns.figures.get('ok')!r}")
check(number(campaigns, "trials", "campaigns") == report["trials"], "campaigns page: trials")
index = Page(open(f"{work}/index.html").read())
check("ut-deployments" in index.ids and index.figures.get("targets_up") == "5", f"index: targets up {index.figures.get('targets_up')!r}")
for shot in ("during", "after"):
    w, h = png_size(f"{art}/{shot}.png")
    check(w == 1400 and h == 2600, f"{shot}.png is {w}x{h}")
if errors:
    print("\n".join("FAIL: " + e for e in errors)); sys.exit(1)
print(f"ok: {len(panels)} panels during and after; T_opt {after.figures['t_opt_s']} s, T* {after.figures['t_star_s']} s, "
      f"FF+FB {after.figures['tracking_ff_fb_mm']} mm, FB only {after.figures['tracking_fb_only_mm']} mm, "
      f"control period p50 {p50} ms p99 {p99} ms (realtime)")
PYEOF
echo "screenshots: $ART/during.png $ART/after.png $ART/campaigns.png $ART/index.png; total $(elapsed) s"
