#!/usr/bin/env python3
"""Progress of a campaign from its services' log files (scripts/demo).

    progress.py LOG_DIR PID

Reads LOG_DIR/learning.log and LOG_DIR/supervisor.log (undertow_launch
--log-dir: one structured line per event, docs/operations.md) every 0.2 s
until process PID (the launcher) has exited, and prints one line per stage:
learning (ILC trials done / total, motions learned, elapsed, ETA), signature,
plan (T_opt), execute (FF+FB and FB-only, done / 2), then the outcome. On a
terminal the line of the running stage is rewritten in place; otherwise a
line is printed at each stage and at each quarter of the learning trials. A
stage that passed between two polls gets its line too.

ETA: the remaining trials of the stage times the mean time of the trials
done so far in it (learning), or of a learning trial (execute).
"""
import os
import re
import sys
import time

KV = re.compile(r'(\w+)=("(?:[^"\\]|\\.)*"|\S*)')


def events(path):
    """(ts_s, fields) for every structured line of path (ts as seconds of the day)."""
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            lines = f.readlines()
    except FileNotFoundError:
        return []
    out = []
    for line in lines:
        if not line.startswith("ts="):
            continue
        fields = {k: v.strip('"') for k, v in KV.findall(line)}
        m = re.match(r"\d{4}-\d\d-\d\dT(\d\d):(\d\d):(\d\d(?:\.\d+)?)Z", fields.get("ts", ""))
        ts = int(m.group(1)) * 3600 + int(m.group(2)) * 60 + float(m.group(3)) if m else 0.0
        out.append((ts, fields))
    return out


def alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    # A zombie child of our parent counts as gone.
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as f:
            return f.read().split(") ", 1)[1][0] != "Z"
    except (FileNotFoundError, IndexError):
        return False


def state(log_dir):
    """The campaign's stage and progress as far as the logs tell."""
    s = {"stage": "starting", "total": 0, "done": 0, "motions": 0, "learned": 0, "t0": None, "last": None,
         "executed": 0, "t_opt": None, "finished": None, "failure": "", "detail": "", "trials": None, "wall_s": None,
         "stages": []}
    for ts, e in events(os.path.join(log_dir, "learning.log")):
        msg = e.get("msg")
        if msg == "learning started":
            s["motions"] = int(e.get("motions", 0))
            s["total"] = s["motions"] * int(e.get("iterations", 0))
            s["t0"] = ts if s["t0"] is None else s["t0"]
        elif msg == "ilc trial" and e.get("ok") == "true":
            s["done"] += 1
            s["last"] = ts
    for ts, e in events(os.path.join(log_dir, "supervisor.log")):
        msg = e.get("msg")
        if msg == "campaign state":
            s["stage"] = e.get("state", s["stage"])
            if s["stage"] in ("init", "wait_services"):
                s["stage"] = "starting"
            if s["stage"] not in s["stages"]:
                s["stages"].append(s["stage"])
            s["detail"] = e.get("detail", "")
        elif msg == "motion learned":
            s["learned"] += 1
        elif msg == "plan received":
            s["t_opt"] = e.get("t_opt_s")
        elif msg == "optimum executed":
            s["executed"] += 1
        elif msg == "campaign finished":
            s["finished"] = e.get("ok") == "true"
            s["failure"] = e.get("failure", "")
            s["trials"], s["wall_s"] = e.get("trials"), e.get("wall_s")
        elif msg == "campaign failed":
            s["finished"] = False
            s["failure"] = e.get("reason", "")
    s["done"] = min(s["done"], s["total"]) if s["total"] else s["done"]
    return s


def mean_trial_s(s):
    if s["t0"] is None or s["last"] is None or s["done"] == 0:
        return None
    return max(s["last"] - s["t0"], 0.0) / s["done"]


def line(s, now_s):
    stage = s["stage"]
    if stage == "learning":
        text = f"learning   {s['done']}/{s['total']} ILC trials, {s['learned']}/{s['motions']} motions learned"
        per = mean_trial_s(s)
        if s["t0"] is not None:
            text += f", {now_s - s['t0']:.1f} s"
        if per is not None and s["total"]:
            text += f", ETA {per * (s['total'] - s['done']):.1f} s"
        return text
    if stage == "signature":
        return "signature  synthesising f1..f4 from the learned patterns"
    if stage == "plan":
        return "plan       minimum-time speed pattern (TOPP)"
    if stage == "refine":
        return f"refine     {s['detail']} (learning where the optimum runs)"
    if stage == "execute":
        text = f"execute    {s['executed']}/2 executions (FF+FB, FB only)"
        if s["t_opt"]:
            text += f", T_opt {float(s['t_opt']):.3f} s"
        per = mean_trial_s(s)
        if per is not None:
            text += f", ETA {per * (2 - s['executed']):.1f} s"
        return text
    return "starting   the services discover each other" if stage == "starting" else stage


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: progress.py LOG_DIR PID")
    log_dir, pid = sys.argv[1], int(sys.argv[2])
    tty = sys.stdout.isatty()
    shown_stage, shown_quarter, width, shown = None, -1, 0, set()
    start = time.monotonic()
    while True:
        running = alive(pid)
        s = state(log_dir)
        # Seconds of the day, as the log timestamps (UTC).
        now_s = time.time() % 86400
        text = line(s, now_s)
        quarter = 4 * s["done"] // s["total"] if s["total"] else -1
        if s["stage"] != shown_stage:
            if tty and shown_stage is not None:
                sys.stdout.write("\n")
            # Stages passed between two polls (signature and plan take milliseconds), in order.
            for past in s["stages"]:
                if past in shown or past in (shown_stage, s["stage"]):
                    continue
                print(f"  [{time.monotonic() - start:5.1f} s] {line(dict(s, stage=past), s['last'] or now_s)}", flush=True)
            shown.update(s["stages"])
            shown_stage, shown_quarter = s["stage"], quarter
            if not tty:
                print(f"  [{time.monotonic() - start:5.1f} s] {text}", flush=True)
        elif not tty and s["stage"] == "learning" and quarter != shown_quarter:
            shown_quarter = quarter
            print(f"  [{time.monotonic() - start:5.1f} s] {text}", flush=True)
        if tty:
            out = f"  [{time.monotonic() - start:5.1f} s] {text}"
            sys.stdout.write("\r" + out.ljust(width))
            width = len(out)
            sys.stdout.flush()
        if not running:
            break
        time.sleep(0.2)
    if tty:
        sys.stdout.write("\n")
    s = state(log_dir)
    if s["finished"] is True:
        print(f"  campaign finished: {s['trials']} trials, T_opt {s['t_opt']} s, campaign wall time {s['wall_s']} s")
    elif s["finished"] is False:
        print(f"  campaign FAILED in stage {s['stage']}: {s['failure']}")
    else:
        print(f"  campaign did not finish (stage {s['stage']}; see {log_dir})")


if __name__ == "__main__":
    main()
