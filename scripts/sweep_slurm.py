#!/usr/bin/python3
"""A sweep as Slurm job arrays: the cases without a result are cut into slices, each array task
runs its slice on one worker pair (scripts/sweep.py --task N) on the cores Slurm allocated it,
each case writing its case.json into the sweep folder on the shared file system. Nothing of the
sweep runs on the login node but planning, checking and collecting (sweep.py --collect, or
--wait, which follows the arrays and then collects).

What a submission checks, so that a cluster's users find out on the login node: the build
exists (never built here, nor by a task: its stamp goes into slurm/tasks.json and every task
checks it), the sweep folder and the files the cases read are visible from a node (a probe job
on the partition), no array of this sweep folder is still queued or running, and the arrays
stay below the cluster's MaxArraySize. A task reads only the sweep folder (its sweep.toml and
slurm/tasks.json, with the cases as planned) and the rig's installation."""
import argparse
import json
import os
import shlex
import shutil
import subprocess
import sys
import time

from sweep_plan import ROOT, SweepError, BIN
from sweep_run import Progress, build_stamp

DEFAULT_SLICE = 25  # cases per task: 25 cases of 20 s take ~1 s on a worker pair
DEFAULT_MAX_ARRAY = 1001  # Slurm's default MaxArraySize


def add_arguments(ap):
    g = ap.add_argument_group("Slurm (docs: README, Sweeps on a cluster)")
    g.add_argument("--slurm", action="store_true",
                   help="submit the cases without a result as Slurm job arrays and print their ids")
    g.add_argument("--wait", action="store_true", help="with --slurm: follow the arrays, then collect")
    g.add_argument("--partition", help="sbatch --partition")
    g.add_argument("--max-concurrent", type=int, help="array tasks at once (--array=...%%N)")
    g.add_argument("--time-limit", help="sbatch --time per task, e.g. 00:30:00")
    g.add_argument("--slice", type=int, default=DEFAULT_SLICE,
                   help=f"cases per array task (default {DEFAULT_SLICE})")
    g.add_argument("--cpus-per-task", type=int, default=2,
                   help="cores per task (default 2: one worker pair; 2N runs N pairs)")
    g.add_argument("--mem", help="sbatch --mem per task, e.g. 1G (a pair needs ~200 MB)")
    g.add_argument("--python", default=sys.executable or "python3",
                   help="the nodes' Python 3.11+ with numpy (default: this one, %(default)s)")
    g.add_argument("--no-probe", action="store_true",
                   help="do not check with a probe job that a node sees the sweep folder")
    g.add_argument("--sbatch-arg", action="append", default=[], metavar="ARG",
                   help="an extra sbatch argument (repeatable), e.g. --sbatch-arg=--qos=low")
    g.add_argument("--task", type=int, help=argparse.SUPPRESS)  # what an array task runs


def tasks_file(folder):
    return os.path.join(folder, "slurm", "tasks.json")


def run(cmd, timeout=60):
    try:
        return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except FileNotFoundError:
        raise SweepError(f"--slurm: {cmd[0]} not found (Debian package slurm-client)")


def active_jobs(folder):
    """The arrays of this sweep folder that Slurm still has queued or running."""
    try:
        with open(tasks_file(folder)) as f:
            jobs = json.load(f).get("jobs", [])
    except (OSError, json.JSONDecodeError):
        return []
    return [j for j in jobs if run(["squeue", "-h", "-j", j, "-o", "%i"]).stdout.strip()]


def max_array_size():
    r = run(["scontrol", "show", "config"])
    for line in r.stdout.splitlines():
        k, _, v = line.partition("=")
        if k.strip() == "MaxArraySize":
            try:
                return int(v.strip())
            except ValueError:
                break
    return DEFAULT_MAX_ARRAY


def probe(a, folder, files):
    """A one-task job on the partition that reads the sweep folder and the cases' files: an
    --out or an experiment the nodes cannot see fails here, not in every task."""
    os.makedirs(os.path.join(folder, "slurm"), exist_ok=True)
    token = os.path.join(folder, "slurm", f"probe-{os.getpid()}")
    with open(token, "w") as f:
        f.write("a node sees the sweep folder\n")
    checks = " && ".join(f"test -r {shlex.quote(p)}" for p in [token] + sorted(files))
    cmd = ["srun", "--quiet", "--ntasks=1", "--time=2", "--job-name=sweep-probe"]
    if a.partition:
        cmd.append(f"--partition={a.partition}")
    cmd += ["sh", "-c", checks + " || { echo unreadable on $(hostname); exit 9; }"]
    try:
        r = run(cmd, timeout=300)
    except subprocess.TimeoutExpired:
        print("sweep: the probe job did not run within 5 min (a busy queue?): the sweep folder's "
              "visibility from the nodes is not checked", file=sys.stderr)
        return
    finally:
        os.unlink(token)
    if r.returncode != 0:
        raise SweepError(f"--out {folder}: a node of the partition cannot read the sweep folder or "
                         f"a file the cases need (the folder must be on a file system the nodes "
                         f"share): {(r.stdout + r.stderr).strip()[-300:]}")


def task_cases(folder, task):
    """The cases array task `task` runs, as the submission planned them, and the build it was
    submitted with."""
    with open(tasks_file(folder)) as f:
        doc = json.load(f)
    slices = doc["slices"]
    if not (0 <= task < len(slices)):
        raise SweepError(f"--task {task}: the submission has {len(slices)} tasks")
    wanted = set(slices[task])
    return [c for c in doc["cases"] if c["case"] in wanted], doc["build"]


def missing_libraries():
    """The shared libraries the executables need that this node does not have."""
    missing = set()
    for exe in ("plant_sim", "controller"):
        r = subprocess.run(["ldd", os.path.join(BIN, exe)], capture_output=True, text=True)
        missing |= {line.split()[0] for line in r.stdout.splitlines() if "not found" in line}
    return sorted(missing)


def submit(a, folder, pending):
    """Submits the pending cases; returns the job ids, or [] if there is nothing to run."""
    if not pending:
        return []
    for k, v in (("--slice", a.slice), ("--max-concurrent", a.max_concurrent),
                 ("--cpus-per-task", a.cpus_per_task)):
        if v is not None and v < 1:
            raise SweepError(f"{k} {v}: at least 1")
    if a.cpus_per_task % 2:
        raise SweepError(f"--cpus-per-task {a.cpus_per_task}: an even number (two cores a pair)")
    if shutil.which("sbatch") is None:
        raise SweepError("--slurm: sbatch not found (Debian package slurm-client, or slurm-wlm)")
    busy = active_jobs(folder)
    if busy:
        raise SweepError(f"--out {folder}: its array {', '.join(busy)} is still queued or running; "
                         f"wait for it (squeue -j {busy[0]}) or cancel it (scancel {busy[0]}) first")
    stamp = build_stamp()  # the build must exist here: never built by a submission or a task
    if not a.no_probe:
        probe(a, folder, {c["experiment_file"] for c in pending} |
              {os.path.join(BIN, e) for e in ("plant_sim", "controller")})
    ids = [c["case"] for c in pending]
    slices = [ids[i:i + a.slice] for i in range(0, len(ids), a.slice)]
    per_array = max_array_size()  # indices 0 .. MaxArraySize - 1
    offsets = list(range(0, len(slices), per_array))
    os.makedirs(os.path.join(folder, "slurm"), exist_ok=True)
    doc = {"slices": slices, "cases": pending, "build": stamp, "jobs": []}
    with open(tasks_file(folder), "w") as f:
        json.dump(doc, f)
    jobs = []
    for offset in offsets:
        n = min(per_array, len(slices) - offset)
        task_cmd = [a.python, os.path.join(ROOT, "scripts", "sweep.py"),
                    os.path.join(folder, "sweep.toml"), "--out", folder, "--task"]
        if a.keep_telemetry:
            task_cmd += ["--keep-telemetry"]
        script = os.path.join(folder, "slurm", f"task_{offset}.sbatch")
        with open(script, "w") as f:
            f.write("#!/bin/bash\n"
                    "# One array task of the sweep: its slice of the cases (slurm/tasks.json).\n"
                    "set -euo pipefail\n"
                    + " ".join(shlex.quote(x) for x in task_cmd)
                    + f' "$((SLURM_ARRAY_TASK_ID + {offset}))"\n')
        array = f"0-{n - 1}" + (f"%{a.max_concurrent}" if a.max_concurrent else "")
        cmd = ["sbatch", "--parsable", f"--array={array}", f"--cpus-per-task={a.cpus_per_task}",
               "--ntasks=1", f"--job-name=sweep-{os.path.basename(os.path.normpath(folder))}",
               f"--output={os.path.join(folder, 'slurm', 'task_%A_%a.log')}"]
        for opt, val in (("--partition", a.partition), ("--time", a.time_limit), ("--mem", a.mem)):
            if val:
                cmd.append(f"{opt}={val}")
        r = run(cmd + a.sbatch_arg + [script])
        if r.returncode != 0:
            raise SweepError(f"sbatch failed: {r.stderr.strip()}"
                             + (f" (arrays {', '.join(jobs)} were submitted)" if jobs else ""))
        jobs.append(r.stdout.strip().split(";")[0])
        doc["jobs"] = jobs
        with open(tasks_file(folder), "w") as f:
            json.dump(doc, f)
    print(f"submitted job array {', '.join(jobs)}: {len(pending)} cases in {len(slices)} tasks of up "
          f"to {a.slice} ({folder})")
    return jobs


def follow(jobs, folder, total, done_before, count_done):
    """Follows the arrays with the local run's progress bar until no task of them is queued or
    running."""
    progress = Progress(total, done_before)
    shown = done_before
    while True:
        left = [j for j in jobs if run(["squeue", "-h", "-j", j, "-o", "%i"]).stdout.strip()]
        done = count_done()
        while shown < done:
            progress.step(True)
            shown += 1
        if not left:
            break  # no task of them left (an id Slurm has forgotten is one that ended)
        time.sleep(1.0)
    if progress.tty:
        sys.stderr.write("\n")
