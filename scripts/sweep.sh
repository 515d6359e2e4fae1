#!/usr/bin/env bash
# Runs a sweep: one experiment over many parameters and seeds, every case in lock-step, case
# after case on worker pairs (two cores each).
#
#   scripts/sweep.sh SWEEP.toml [--out DIR] [--jobs N] [--fresh] [--no-plots] [--report FILE]
#                    [--keep-telemetry] [--limit N]
#   scripts/sweep.sh SWEEP.toml --slurm [--wait] [--partition P] [--max-concurrent N]
#                    [--time-limit T] [--slice N] [--cpus-per-task N] [--mem M]
#                    [--python PATH] [--no-probe] [--sbatch-arg ARG]   (Slurm job arrays)
#   scripts/sweep.sh SWEEP.toml --collect                            (results so far)
#
# SWEEP.toml: see config/sweeps/ and scripts/sweep.py --help. Writes runs/sweeps/<name>/
# (cases.csv, failed.txt, report.md, plots/); an interrupted sweep resumes when run again.
# A local sweep builds the rig first where needed (scripts/setup.sh), unless an array of a
# sweep is queued or running; --slurm and --collect never build: they use the build there is,
# and say so if there is none.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build=1
for arg in "$@"; do
  case "$arg" in --slurm|--collect|--task|-h|--help) build=0 ;; esac
done
# Never a rebuild behind a sweep's array that is queued or running (its tasks would find another
# build than the one submitted, and refuse to run).
if ((build)) && command -v squeue >/dev/null 2>&1 &&
   timeout 10 squeue -h -u "$(id -un)" -o %j 2>/dev/null | grep -q '^sweep-'; then
  echo "sweep.sh: a sweep's array is queued or running on Slurm: not rebuilding behind it" \
       "(this sweep runs on the build there is)" >&2
  build=0
fi
if ((build)); then
  log="$(mktemp)"
  if ! "$root/scripts/setup.sh" >"$log" 2>&1; then
    echo "sweep.sh: scripts/setup.sh failed (a sweep on a cluster's login node needs no build" \
         "step: build once, then --slurm); its last lines:" >&2
    tail -n 15 "$log" >&2
    rm -f "$log"
    exit 2
  fi
  rm -f "$log"
fi
py=/usr/bin/python3
[ -x "$py" ] || py=python3
exec "$py" "$root/scripts/sweep.py" "$@"
