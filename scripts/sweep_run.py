#!/usr/bin/python3
"""Running a sweep's cases: each as its own lock-step rig instance on a pair of cores,
its figures from its summary, resumed where a case already has its result."""
import concurrent.futures as cf
import json
import math
import os
import shutil
import subprocess
import sys
import threading
import time
import tomllib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import summarize  # noqa: E402
from sweep_plan import SweepError, lookup, BIN  # noqa: E402


def figure(summary, key):
    v = lookup(summary, key)
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None


def run_case(case, folder, slot, cores, name, figures, diverged_if, keep):
    out = os.path.join(folder, "cases", f"{case['case']:04d}")
    shutil.rmtree(out, ignore_errors=True)
    os.makedirs(out)
    sets = case["sets"] + [f'rig.instance="sweep-{os.getpid()}-{slot}"',
                           f"rig.controller_core={cores[0]}", f"rig.plant_core={cores[1]}"]
    procs = []
    for exe in ("plant_sim", "controller"):
        cmd = [os.path.join(BIN, exe), "--config", case["experiment_file"], "--out", out, "--lockstep"]
        for s in sets:
            cmd += ["--set", s]
        procs.append(subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True))
    errs = [p.communicate()[1] for p in procs]
    codes = [p.returncode for p in procs]
    summary, _ = summarize.summarize_run(out, plant_exit=codes[0], controller_exit=codes[1])
    if STOP.is_set() or any(c < 0 for c in codes) or cut_short(out, summary):
        return None  # stopped by Ctrl-C or a signal: not a result, run again on resume
    figs = {k: figure(summary, k) for k in figures}
    status, why = "ok", ""
    if any(codes):
        status = "failed"
        why = f"plant_sim exited {codes[0]}, controller exited {codes[1]}: " + \
              " ".join(e.strip().splitlines()[-1] for e in errs if e.strip())[:300]
    else:
        bad = [k for k, v in figs.items() if v is None or not math.isfinite(v)]
        over = [k for k, lim in diverged_if.items() if figs.get(k) is not None and abs(figs[k]) > lim]
        if bad or over:
            status = "diverged"
            why = "; ".join([f"{k} is not a finite number" for k in bad] +
                            [f"{k} = {figs[k]:.4g} beyond {diverged_if[k]:.4g}" for k in over])
    if not keep:
        for f in ("plant.csv", "controller.csv"):
            if os.path.exists(os.path.join(out, f)):
                os.unlink(os.path.join(out, f))
    plant_side = summarize.load_json(os.path.join(out, "plant_summary.json")) or {}
    result = {"case": case["case"], "params": case["params"], "sets": case["sets"],
              "status": status, "why": why, "figures": figs,
              "loop_wall_s": plant_side.get("loop_wall_s")}  # case.json only: not deterministic
    with open(os.path.join(out, "case.json"), "w") as f:
        json.dump(result, f, indent=1)
    return result


STOP = threading.Event()  # Ctrl-C: the cases running now are not recorded


def cut_short(out, summary):
    """A run that ended early without an error (its processes were asked to stop)."""
    try:
        with open(os.path.join(out, "config.toml"), "rb") as f:
            exp = tomllib.load(f)["experiment"]
    except (OSError, KeyError, tomllib.TOMLDecodeError):
        return False
    d = summary.get("duration_s")
    return summary.get("complete") and d is not None and d + exp.get("period_s", 1e-3) < exp["duration_s"]


def run_cases(pending, folder, pairs, name, figures, diverged_if, keep, on_result):
    """Runs the cases, as many at once as there are pairs of cores, calling on_result(result)
    for each finished one; returns True if interrupted (Ctrl-C)."""
    free = list(range(len(pairs)))
    lock = threading.Lock()

    def work(case):
        with lock:
            slot = free.pop()
        try:
            return run_case(case, folder, slot, pairs[slot], name, figures, diverged_if, keep)
        finally:
            with lock:
                free.append(slot)

    with cf.ThreadPoolExecutor(max_workers=len(pairs)) as pool:
        futures = [pool.submit(work, c) for c in pending]
        try:
            for fut in cf.as_completed(futures):
                r = fut.result()
                if r is not None:
                    on_result(r)
        except KeyboardInterrupt:
            STOP.set()
            for fu in futures:
                fu.cancel()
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
    # Resumed only if it is the same case (a changed sweep file runs it again).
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
