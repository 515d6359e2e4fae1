#!/usr/bin/env bash
# Runs a sweep: one experiment over many parameters and seeds, every case in lock-step.
#
#   scripts/sweep.sh SWEEP.toml [--out DIR] [--jobs N] [--fresh] [--no-plots] [--report FILE]
#   scripts/sweep.sh SWEEP.toml --slurm [--wait] [--partition P] [--max-concurrent N]
#                    [--time-limit T] [--slice N] [--sbatch-arg ARG]   (a Slurm job array)
#   scripts/sweep.sh SWEEP.toml --collect                            (results so far)
#
# SWEEP.toml: see config/sweeps/ and scripts/sweep.py --help. Writes runs/sweeps/<name>/
# (cases.csv, failed.txt, report.md, plots/); an interrupted sweep resumes when run again.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup.sh" >/dev/null
py=/usr/bin/python3
[ -x "$py" ] || py=python3
exec "$py" "$root/scripts/sweep.py" "$@"
