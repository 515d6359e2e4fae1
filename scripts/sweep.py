#!/usr/bin/python3
"""Runs one experiment over many parameters and seeds, in lock-step, and tabulates the results.

usage: sweep.py SWEEP.toml [--out DIR] [--jobs N] [--fresh] [--no-plots] [--report FILE]
                [--keep-telemetry] [--limit N]

A sweep file names an experiment and what varies ([[vary]] entries, see config/sweeps/):
  values = [...]                          a list
  range = {from = A, to = B, step = S}    inclusive (or count = N instead of step)
  factors = [...]                         times the experiment's own value of the key
  random = {distribution = "uniform", low = A, high = B, count = N}   (or "normal" with
           mean/sd, "lognormal" with median/sigma), drawn from [sweep] seed
The special key "experiment" varies the experiment file, "theta_prior_error" starts the
estimator from the plant's true theta times (1 + e), (1 - e), ... alternating over theta21..42.
Every combination is one case (zip = true in [sweep]: the lists go together instead). Each case
runs as its own rig instance on its own pair of cores, as many at once as the cores allow.

The sweep folder (default runs/sweeps/<name>/) holds cases.csv (one row per case: its
parameters and figures), failed.txt (cases that failed or diverged: recorded, not fatal),
report.md (the figures' mean and spread per group), plots/<figure>_vs_<parameter>.png and
sweep.json (wall time). Run again and it resumes: cases already done are skipped. The same
sweep file gives the same cases.csv.
"""
import argparse
import json
import os
import shutil
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from sweep_plan import SweepError, load_sweep, plan_cases, ROOT, DEFAULT_FIGURES  # noqa: E402
from sweep_run import run_cases, done_before, Progress, slots  # noqa: E402
from sweep_report import write_cases_csv, write_report, write_plots  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("sweep")
    ap.add_argument("--out", help="sweep folder (default runs/sweeps/<name>)")
    ap.add_argument("--jobs", type=int, help="cases at once (default: cores / 2)")
    ap.add_argument("--fresh", action="store_true", help="discard the cases done before")
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument("--report", help="also write report.md here (e.g. report/sweeps/NAME.md)")
    ap.add_argument("--keep-telemetry", action="store_true", help="keep each case's CSV files")
    ap.add_argument("--limit", type=int, help="only the first N cases (a quick look, or timing)")
    a = ap.parse_args()
    try:
        sw = load_sweep(a.sweep)
        figures = sw.get("figures", DEFAULT_FIGURES)
        diverged_if = sw.get("diverged_if", {})
        if not isinstance(figures, list) or not all(isinstance(f, str) for f in figures):
            raise SweepError(f"{a.sweep}: key 'sweep.figures': a list of summary keys")
        keys, kinds, cases = plan_cases(sw)
        if a.limit is not None:
            if a.limit < 1:
                raise SweepError(f"--limit {a.limit}: at least 1")
            cases = cases[:a.limit]
        pairs = slots(a.jobs)
    except SweepError as e:
        print(f"sweep: {e}", file=sys.stderr)
        return 2
    folder = a.out or os.path.join(ROOT, "runs", "sweeps", sw["name"])
    if a.fresh:
        shutil.rmtree(folder, ignore_errors=True)
    os.makedirs(os.path.join(folder, "cases"), exist_ok=True)
    shutil.copyfile(a.sweep, os.path.join(folder, "sweep.toml"))
    results = {}
    pending = []
    for c in cases:
        r = done_before(folder, c)
        if r is not None and r.get("figures", {}).keys() == set(figures):
            results[c["case"]] = r
        else:
            pending.append(c)
    print(f"sweep {sw['name']}: {len(cases)} cases ({len(results)} done before), "
          f"{len(pairs)} at once on cores {pairs}", file=sys.stderr)
    t0 = time.monotonic()
    progress = Progress(len(cases), len(results))

    def record(r):
        results[r["case"]] = r
        progress.step(r["status"] == "ok")

    interrupted = run_cases(pending, folder, pairs, sw["name"], figures, diverged_if,
                            a.keep_telemetry, record)
    if progress.tty:
        sys.stderr.write("\n")
    wall = time.monotonic() - t0
    ordered = [results[c["case"]] for c in cases if c["case"] in results]
    write_cases_csv(folder, keys, kinds, figures, ordered)
    if interrupted:
        print(f"sweep: interrupted; {len(ordered)} of {len(cases)} cases done, run again to resume",
              file=sys.stderr)
        return 130
    try:
        write_report(folder, sw, keys, kinds, figures, ordered, a.report)
    except SweepError as e:
        print(f"sweep: {e}", file=sys.stderr)
        return 2
    if not a.no_plots:
        write_plots(folder, keys, kinds, figures, ordered)
    with open(os.path.join(folder, "sweep.json"), "w") as f:
        json.dump({"name": sw["name"], "cases": len(cases), "run_now": len(pending),
                   "jobs": len(pairs), "wall_s": wall,
                   "failed": sum(r["status"] != "ok" for r in ordered)}, f, indent=1)
    nfail = sum(r["status"] != "ok" for r in ordered)
    print(f"sweep {sw['name']}: {len(pending)} cases run in {wall:.1f} s ({len(cases)} in all, "
          f"{nfail} failed or diverged): {folder}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
