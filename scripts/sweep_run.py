#!/usr/bin/python3
"""Running a sweep's cases: one worker pair per pair of cores runs case after case in
lock-step (scripts/sweep_workers.py), each case's figures from its record in memory, resumed
where a case already has its result."""
import hashlib
import json
import math
import os
import shutil
import signal
import socket
import sys
import threading
import time
import tomllib
import traceback

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import summarize  # noqa: E402
from sweep_plan import SweepError, lookup, BIN  # noqa: E402
from sweep_workers import ROLES, WorkerPair  # noqa: E402


def figure(summary, key):
    v = lookup(summary, key)
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None


# What a case keeps in its folder: case.json always; a failed or diverged case its whole run
# (logs, summaries, configuration) to be looked at; --keep-telemetry every case's, CSV too.
KEEP_ALWAYS = {"case.json"}


def run_case(case, folder, pair, figures, diverged_if, keep, stamp):
    """Runs one case on a worker pair; returns its result (case.json), or None if it was
    stopped by Ctrl-C (not a result: run again on resume)."""
    out = os.path.join(folder, "cases", f"{case['case']:04d}")
    shutil.rmtree(out, ignore_errors=True)
    os.makedirs(out)
    # Each case its own instance: the wire of the case before is never the one it opens.
    sets = case["sets"] + [f'rig.instance="sweep-{os.getpid()}-{pair.cores[0]}-{case["case"]}"',
                           f"rig.controller_core={pair.cores[0]}", f"rig.plant_core={pair.cores[1]}"]
    if not keep:
        sets.append("rig.recordings=[]")
    replies, ended = pair.run(case["experiment_file"], out, sets, case_timeout_s(case))
    if STOP.is_set():
        return None
    gone = {r: e for r, e in (ended or {}).items() if isinstance(e, int)}  # exit code, -signal
    codes = [replies[r].code if replies[r].code is not None else gone.get(r)
             for r in ("plant", "controller")]
    summary, _ = summarize.summarize_run(
        out, plant_exit=codes[0], controller_exit=codes[1],
        records={r: replies[r].records for r in ("plant", "controller")})
    if cut_short(case, summary):
        return None  # its processes were asked to stop: not a result, run again on resume
    figs = {k: figure(summary, k) for k in figures}
    status, why, cause = "ok", "", None
    if ended is not None:
        # A worker died or hung: the pair was stopped and starts again for the next case.
        status = "failed"
        how = {r: ("hung (stopped after %.0f s)" % case_timeout_s(case) if e == "hung" else
                   "stopped with its peer" if e == "peer" else
                   f"died ({signal_name(e)})" if e < 0 else f"exited {e}")
               for r, e in ended.items() if replies[r].code is None}
        tails = [t for r in how for t in pair.stderr_tail(r)[-1:]]
        why = "; ".join(f"{EXE[r]} {h}" for r, h in how.items()) + \
            (": " + " ".join(tails)[:300] if tails else "")
        # Before its first sample it is the node's (a library missing or not the one built
        # against): another node, or a resubmission, may run it. After, it is the case's own.
        failing = [r for r in how if ended[r] != "peer"]
        cause = "case" if any(replies[r].started for r in failing) else "node"
    elif any(codes):
        status, cause = "failed", "case"
        tails = [pair.stderr_tail(r)[-1] for r in ("plant", "controller") if pair.stderr_tail(r)]
        why = f"plant_sim exited {codes[0]}, controller exited {codes[1]}: " + " ".join(tails)[:300]
    else:
        bad = [k for k, v in figs.items() if v is None or not math.isfinite(v)]
        over = [k for k, lim in diverged_if.items() if figs.get(k) is not None and abs(figs[k]) > lim]
        if bad or over:
            status, cause = "diverged", "case"
            why = "; ".join([f"{k} is not a finite number" for k in bad] +
                            [f"{k} = {figs[k]:.4g} beyond {diverged_if[k]:.4g}" for k in over])
    plant_side = summarize.load_json(os.path.join(out, "plant_summary.json")) or {}
    result = {"case": case["case"], "params": case["params"], "sets": case["sets"],
              "status": status, "why": why, "figures": figs,
              # case.json only (not cases.csv): not deterministic, or of the node
              "cause": cause, "node": os.environ.get("SLURMD_NODENAME") or socket.gethostname(),
              "build": stamp,
              "loop_wall_s": plant_side.get("loop_wall_s")}
    if status == "ok" and not keep:
        for f in os.listdir(out):
            if f not in KEEP_ALWAYS:
                os.unlink(os.path.join(out, f))
    with open(os.path.join(out, "case.json"), "w") as f:
        json.dump(result, f, indent=1)
    return result


EXE = dict(ROLES)


def build_stamp():
    """The build the cases run on, a digest of the two executables (an FMU's or a law
    library's build is its own): each case records it, a Slurm task checks it."""
    h = hashlib.sha256()
    for _, exe in ROLES:
        try:
            with open(os.path.join(BIN, exe), "rb") as f:
                h.update(f.read())
        except OSError as e:
            raise SweepError(f"no build to run the cases on: {e} (build the rig first: scripts/setup.sh)")
    return h.hexdigest()[:16]


def signal_name(code):
    try:
        return signal.Signals(-code).name
    except ValueError:
        return f"signal {-code}"


_timing = {}


def case_timing(case):
    """The case's duration and period (its sets over its experiment file's, whose
    [experiment] is read once per file)."""
    f = case["experiment_file"]
    if f not in _timing:
        try:
            with open(f, "rb") as fh:
                exp = tomllib.load(fh)["experiment"]
            _timing[f] = (float(exp["duration_s"]), float(exp.get("period_s", 1e-3)))
        except (OSError, KeyError, ValueError, tomllib.TOMLDecodeError):
            _timing[f] = (None, 1e-3)
    duration, period = _timing[f]
    for s in case["sets"]:
        key, _, value = s.partition("=")
        try:
            if key == "experiment.duration_s":
                duration = float(value)
            elif key == "experiment.period_s":
                period = float(value)
        except ValueError:
            pass  # the case's own loader names it
    return duration, period


def case_timeout_s(case):
    """Longer than any lock-step case takes: its duration as if in real time, and a minute."""
    return 60.0 + (case_timing(case)[0] or 600.0)


def cut_short(case, summary):
    """A run that ended early without an error (its processes were asked to stop)."""
    duration, period = case_timing(case)
    d = summary.get("duration_s")
    return bool(summary.get("complete") and d is not None and duration is not None and
                d + period < duration)


STOP = threading.Event()  # Ctrl-C: the cases running now are not recorded


def run_cases(pending, folder, pairs, figures, diverged_if, keep, on_result, stamp=None, env=None):
    """Runs the cases on one worker pair per pair of cores, calling on_result(result) for each
    finished one; returns True if interrupted (Ctrl-C)."""
    queue = list(pending)  # the cases no pair has taken yet
    lock = threading.Lock()

    def work(cores):
        pair = WorkerPair(cores, env)
        try:
            while not STOP.is_set():
                with lock:
                    if not queue:
                        return
                    case = queue.pop(0)
                try:
                    r = run_case(case, folder, pair, figures, diverged_if, keep, stamp)
                except Exception:  # the sweep's own fault: said, the case left without a result
                    print(f"sweep: case {case['case']}: " + traceback.format_exc(), file=sys.stderr)
                    pair.stop()
                    continue
                if r is not None:
                    with lock:
                        on_result(r)
        finally:
            pair.stop()

    threads = [threading.Thread(target=work, args=(c,), daemon=True) for c in pairs]
    for t in threads:
        t.start()
    try:
        for t in threads:
            while t.is_alive():
                t.join(0.2)
    except KeyboardInterrupt:
        STOP.set()
        for t in threads:
            t.join()
        return True
    return False


def done_before(folder, case):
    p = os.path.join(folder, "cases", f"{case['case']:04d}", "case.json")
    if not os.path.exists(p):
        return None
    try:
        with open(p) as f:
            r = json.load(f)
    except (OSError, json.JSONDecodeError):
        return None
    # Resumed only if it is the same case (a changed sweep file runs it again), and not one
    # that failed for its node's sake (another node, or a later try, may run it).
    if r.get("cause") == "node":
        return None
    return r if r.get("params") == case["params"] and r.get("sets") == case["sets"] else None


class Progress:
    def __init__(self, total, done):
        self.total, self.done, self.failed = total, done, 0
        self.t0 = time.monotonic()
        self.tty = sys.stderr.isatty()
        self.last_line = -1
        self.lock = threading.Lock()

    def step(self, ok):
        with self.lock:
            self.done += 1
            self.failed += 0 if ok else 1
            self.show()

    def show(self):
        frac = self.done / self.total if self.total else 1.0
        bar = "#" * int(30 * frac) + "." * (30 - int(30 * frac))
        el = time.monotonic() - self.t0
        text = f"[{bar}] {self.done}/{self.total} cases, {self.failed} failed/diverged, {el:.0f} s"
        if self.tty:
            sys.stderr.write("\r" + text)
            sys.stderr.flush()
        elif int(frac * 10) != self.last_line:  # a line every tenth in logs
            self.last_line = int(frac * 10)
            print(text, file=sys.stderr)


def slots(jobs):
    cores = sorted(os.sched_getaffinity(0))
    pairs = [(cores[2 * j], cores[2 * j + 1]) for j in range(len(cores) // 2)]
    if not pairs:
        raise SweepError("a lock-step case needs two cores; this process may use "
                         f"{len(cores)}")
    if jobs is None:
        jobs = len(pairs)
    if jobs < 1 or jobs > len(pairs):
        raise SweepError(f"--jobs {jobs}: between 1 and {len(pairs)} here (two cores per case, "
                         f"cores {','.join(map(str, cores))})")
    return pairs[:jobs]


# ---- outputs -------------------------------------------------------------------------------
