#!/usr/bin/python3
"""A sweep as one Slurm job array: the cases without a result are cut into slices, each
array task runs its slice (scripts/sweep.py --task N) on the two or more cores Slurm allocated
to it, each case as its own lock-step rig instance writing its case.json into the sweep folder
on the shared file system. Nothing of the sweep runs on the login node but planning and
collecting (sweep.py --collect, or --wait, which follows the array and then collects)."""
import argparse
import json
import os
import shlex
import subprocess
import sys
import time

from sweep_plan import ROOT, SweepError
from sweep_run import Progress

DEFAULT_SLICE = 25  # cases per task: 25 cases of 20 s take ~10 s, well over Slurm's per-task cost


def add_arguments(ap):
    g = ap.add_argument_group("Slurm (docs: README, Sweeps on a cluster)")
    g.add_argument("--slurm", action="store_true",
                   help="submit the cases without a result as one Slurm job array and print its id")
    g.add_argument("--wait", action="store_true", help="with --slurm: follow the array, then collect")
    g.add_argument("--partition", help="sbatch --partition")
    g.add_argument("--max-concurrent", type=int, help="array tasks at once (--array=...%%N)")
    g.add_argument("--time-limit", help="sbatch --time per task, e.g. 00:30:00")
    g.add_argument("--slice", type=int, default=DEFAULT_SLICE,
                   help=f"cases per array task (default {DEFAULT_SLICE})")
    g.add_argument("--sbatch-arg", action="append", default=[], metavar="ARG",
                   help="an extra sbatch argument (repeatable), e.g. --sbatch-arg=--qos=low")
    g.add_argument("--task", type=int, help=argparse.SUPPRESS)  # what an array task runs


def tasks_file(folder):
    return os.path.join(folder, "slurm", "tasks.json")


def task_cases(folder, task, cases):
    """The cases array task `task` runs (as the submission wrote them)."""
    with open(tasks_file(folder)) as f:
        slices = json.load(f)["slices"]
    if not (0 <= task < len(slices)):
        raise SweepError(f"--task {task}: the submission has {len(slices)} tasks")
    wanted = set(slices[task])
    return [c for c in cases if c["case"] in wanted]


def submit(a, folder, pending):
    """Submits the pending cases; returns the job id, or None if there is nothing to run."""
    if not pending:
        return None
    if a.slice < 1:
        raise SweepError(f"--slice {a.slice}: at least 1")
    if a.max_concurrent is not None and a.max_concurrent < 1:
        raise SweepError(f"--max-concurrent {a.max_concurrent}: at least 1")
    ids = [c["case"] for c in pending]
    slices = [ids[i:i + a.slice] for i in range(0, len(ids), a.slice)]
    os.makedirs(os.path.join(folder, "slurm"), exist_ok=True)
    with open(tasks_file(folder), "w") as f:
        json.dump({"slices": slices}, f)
    py = sys.executable or "python3"
    task_cmd = [py, os.path.join(ROOT, "scripts", "sweep.py"), os.path.abspath(a.sweep),
                "--out", folder, "--task", "$SLURM_ARRAY_TASK_ID"]
    if a.limit is not None:
        task_cmd += ["--limit", str(a.limit)]
    if a.keep_telemetry:
        task_cmd += ["--keep-telemetry"]
    script = os.path.join(folder, "slurm", "task.sbatch")
    with open(script, "w") as f:
        f.write("#!/bin/bash\n"
                "# One array task of the sweep: its slice of the cases (slurm/tasks.json).\n"
                "set -euo pipefail\n"
                + " ".join(shlex.quote(x) if not x.startswith("$") else f'"{x}"' for x in task_cmd)
                + "\n")
    array = f"0-{len(slices) - 1}" + (f"%{a.max_concurrent}" if a.max_concurrent else "")
    cmd = ["sbatch", "--parsable", f"--array={array}", "--cpus-per-task=2", "--ntasks=1",
           f"--job-name=sweep-{os.path.basename(os.path.normpath(folder))}",
           f"--output={os.path.join(folder, 'slurm', 'task_%A_%a.log')}"]
    if a.partition:
        cmd.append(f"--partition={a.partition}")
    if a.time_limit:
        cmd.append(f"--time={a.time_limit}")
    cmd += a.sbatch_arg + [script]
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    except FileNotFoundError:
        raise SweepError("--slurm: sbatch not found (Debian package slurm-client, or slurm-wlm)")
    if r.returncode != 0:
        raise SweepError(f"sbatch failed: {r.stderr.strip()}")
    job = r.stdout.strip().split(";")[0]
    print(f"submitted job array {job}: {len(pending)} cases in {len(slices)} tasks of up to "
          f"{a.slice} ({folder})")
    return job


def follow(job, folder, total, done_before, count_done):
    """Follows the array with the local run's progress bar until no task of it is queued or
    running."""
    progress = Progress(total, done_before)
    shown = done_before
    while True:
        r = subprocess.run(["squeue", "-h", "-j", job, "-o", "%i"], capture_output=True, text=True)
        done = count_done()
        while shown < done:
            progress.step(True)
            shown += 1
        if r.returncode != 0 or not r.stdout.strip():
            break  # no task of it left (an id Slurm has forgotten is one that ended)
        time.sleep(1.0)
    if progress.tty:
        sys.stderr.write("\n")
