#!/usr/bin/env bash
# A control law's scorecard, in lock-step: references, a load step, plant deviations, ADC
# noise, an extra delay and the closed-loop frequency response, beside backstepping (Table 5)
# and PID (Table 3).
#
#   scripts/scorecard.sh EXPERIMENT_OR_LAW [--set KEY=VALUE ...] [--out DIR] [--fresh]
#                        [--no-baselines] [--no-plots]
#
# Writes runs/scorecards/<name>/ (scorecard.md, scorecard.json, bode.png, errors.png); see
# scripts/scorecard.py --help.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup.sh" >/dev/null
py=/usr/bin/python3
[ -x "$py" ] || py=python3
exec "$py" "$root/scripts/scorecard.py" "$@"
