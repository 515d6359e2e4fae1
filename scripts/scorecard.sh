#!/usr/bin/env bash
# A control law's scorecard, in lock-step: references, a load step, plant deviations, ADC
# noise, an extra delay and the closed-loop frequency response, beside backstepping (Table 5)
# and PID (Table 3).
#
#   scripts/scorecard.sh EXPERIMENT_OR_LAW [--set KEY=VALUE ...] [--out DIR] [--fresh]
#                        [--no-baselines] [--no-plots] [--no-build]
#
# Writes runs/scorecards/<name>/ (scorecard.md, scorecard.json, bode.png, errors.png); see
# scripts/scorecard.py --help. --no-build: no package check or build first (setup.sh returns at
# once anyway when nothing changed). The exit status is 1 if any case failed (each named).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build=1
args=()
for a in "$@"; do
  if [ "$a" = "--no-build" ]; then build=0; else args+=("$a"); fi
done
if ((build)) || [ ! -x "$root/build/bin/plant_sim" ]; then
  "$root/scripts/setup.sh" >/dev/null
fi
py=/usr/bin/python3
[ -x "$py" ] || py=python3
exec "$py" "$root/scripts/scorecard.py" ${args[@]+"${args[@]}"}
