#!/usr/bin/python3
"""Runs one experiment over many parameters and seeds, in lock-step, and tabulates the results.

usage: sweep.py SWEEP.toml [--out DIR] [--jobs N] [--fresh] [--no-plots] [--report FILE]
                [--keep-telemetry] [--limit N] [--collect]
                [--slurm [--wait] [--partition P] [--max-concurrent N] [--time-limit T]
                 [--slice N] [--sbatch-arg ARG]]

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
sweep file gives the same cases.csv. --slurm runs the cases as one Slurm job array instead
(scripts/sweep_slurm.py), --collect builds the outputs from the results so far.
"""
import argparse
import json
import os
import shutil
import socket
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from sweep_plan import SweepError, load_sweep, plan_cases, ROOT, DEFAULT_FIGURES  # noqa: E402
from sweep_run import run_cases, done_before, Progress, slots, build_stamp  # noqa: E402
from sweep_report import write_cases_csv, write_report, write_plots  # noqa: E402
import sweep_slurm  # noqa: E402


def collect(folder, sw, keys, kinds, figures, cases, report, plots, quiet=False):
    """cases.csv, report.md and the plots from the case.json files the cases wrote (here or as
    Slurm's tasks); returns the cases that have no result yet."""
    results = {}
    for c in cases:
        r = done_before(folder, c)
        if r is not None and r.get("figures", {}).keys() == set(figures):
            results[c["case"]] = r
    ordered = [results[c["case"]] for c in cases if c["case"] in results]
    missing = [c for c in cases if c["case"] not in results]
    write_cases_csv(folder, keys, kinds, figures, ordered)
    if not missing:
        write_report(folder, sw, keys, kinds, figures, ordered, report)
        if plots:
            write_plots(folder, keys, kinds, figures, ordered)
    elif not quiet:
        print(f"sweep {sw['name']}: {len(missing)} of {len(cases)} cases have no result yet "
              f"(run again, or resubmit with --slurm): "
              + " ".join(str(c["case"]) for c in missing[:40]) + (" ..." if len(missing) > 40 else ""),
              file=sys.stderr)
    return ordered, missing


def run_task(a):
    """One Slurm array task: its slice of the cases, as the submission planned them, on one
    worker pair per two of the cores Slurm gave it. Exits 4 (the cases stay without a result,
    for the next submission) where this node cannot run them: another build than the one
    submitted, a library missing, a worker that died before its first sample."""
    folder = a.out
    try:
        sw = load_sweep(a.sweep)  # the sweep folder's copy: its figures and limits
        cases, stamp = sweep_slurm.task_cases(folder, a.task)
        missing = sweep_slurm.missing_libraries()
        if missing:
            raise SweepError(f"this node ({socket.gethostname()}) lacks {', '.join(missing)}: "
                             "see the README's list of what nodes need")
        here = build_stamp()
        if here != stamp:
            raise SweepError(f"the build here ({here}) is not the one submitted ({stamp}): "
                             "it changed behind the array; resubmit")
        pairs = slots(None)
    except SweepError as e:
        print(f"sweep task {a.task}: {e}", file=sys.stderr)
        return 4
    node = []
    run_cases([c for c in cases if done_before(folder, c) is None], folder, pairs,
              sw.get("figures", DEFAULT_FIGURES), sw.get("diverged_if", {}), a.keep_telemetry,
              lambda r: node.append(r) if r.get("cause") == "node" else None, stamp)
    if node:
        print(f"sweep task {a.task}: {len(node)} cases failed for this node "
              f"({socket.gethostname()}): {node[0]['why']}", file=sys.stderr)
        return 4
    return 0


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
    ap.add_argument("--collect", action="store_true",
                    help="only build cases.csv, report.md and the plots from the results there")
    sweep_slurm.add_arguments(ap)
    a = ap.parse_args()
    if a.task is not None:
        return run_task(a)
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
        folder = a.out or os.path.join(ROOT, "runs", "sweeps", sw["name"])
        if a.collect:
            ordered, missing = collect(folder, sw, keys, kinds, figures, cases, a.report, not a.no_plots)
            print(f"sweep {sw['name']}: {len(ordered)} of {len(cases)} cases collected: {folder}")
            return 3 if missing else 0
        if a.slurm:
            if a.fresh:
                shutil.rmtree(folder, ignore_errors=True)
            os.makedirs(os.path.join(folder, "cases"), exist_ok=True)
            shutil.copyfile(a.sweep, os.path.join(folder, "sweep.toml"))
            pending = [c for c in cases if done_before(folder, c) is None or
                       done_before(folder, c).get("figures", {}).keys() != set(figures)]
            jobs = sweep_slurm.submit(a, folder, pending)
            if not jobs:
                print(f"sweep {sw['name']}: every case has its result; collecting", file=sys.stderr)
            elif not a.wait:
                return 0
            else:
                sweep_slurm.follow(jobs, folder, len(cases), len(cases) - len(pending),
                                   lambda: sum(done_before(folder, c) is not None for c in cases))
            ordered, missing = collect(folder, sw, keys, kinds, figures, cases, a.report, not a.no_plots)
            print(f"sweep {sw['name']}: {len(ordered)} of {len(cases)} cases: {folder}")
            return 3 if missing else 0
        pairs = slots(a.jobs)
        if shutil.which("squeue") and sweep_slurm.active_jobs(folder):
            raise SweepError(f"--out {folder}: an array of it is still queued or running on Slurm "
                             "(scripts/sweep.sh SWEEP --collect shows what it has done)")
    except SweepError as e:
        print(f"sweep: {e}", file=sys.stderr)
        return 2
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

    interrupted = run_cases(pending, folder, pairs, figures, diverged_if, a.keep_telemetry, record,
                            build_stamp())
    if progress.tty:
        sys.stderr.write("\n")
    wall = time.monotonic() - t0
    if interrupted:
        collect(folder, sw, keys, kinds, figures, cases, None, False, quiet=True)
        print(f"sweep: interrupted; {len(results)} of {len(cases)} cases done, run again to resume",
              file=sys.stderr)
        return 130
    try:
        ordered, _ = collect(folder, sw, keys, kinds, figures, cases, a.report, not a.no_plots)
    except SweepError as e:
        print(f"sweep: {e}", file=sys.stderr)
        return 2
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
