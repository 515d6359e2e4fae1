#!/usr/bin/env bash
# Runs one HIL experiment: plant_sim and controller, each pinned to its own core (rig.plant_core,
# rig.controller_core), joined by the virtual wire (or DAQ cards, wire.kind = "comedi").
#
#   scripts/run_hil.sh [EXPERIMENT|FILE.toml] [--lockstep] [--duration S] [--out DIR]
#                      [--set key=value]... [--no-plots] [--no-build] [--grace S]
#
# EXPERIMENT is a name under config/experiments/ (default: adaptive, the paper's adaptive loop).
# Writes runs/<time>-<experiment>/: config.toml, plant.csv, controller.csv, events.log,
# summary.json and PNG plots. Ctrl-C stops both processes cleanly.
# If one process fails or dies, the other runs on for the grace period (--grace, default 0.5 s)
# so that its record shows the safe-state transition, and is then stopped; the summary is
# written from what exists ("complete": false, how each ended) and the exit status is 1.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

experiment="adaptive"
args=()
out=""
plots=1
build=1
grace=0.5
while (($#)); do
  case "$1" in
    --lockstep) args+=(--lockstep) ;;
    --duration) args+=(--duration "$2"); shift ;;
    --out) out="$2"; shift ;;
    --set) args+=(--set "$2"); shift ;;
    --no-plots) plots=0 ;;
    --no-build) build=0 ;;
    --grace) grace="$2"; shift ;;
    -h|--help) sed -n '2,/^set /p' "$0" | grep '^#' | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "run_hil.sh: unknown option '$1'" >&2; exit 2 ;;
    *) experiment="$1" ;;
  esac
  shift
done

if [[ "$experiment" == *.toml ]]; then
  config="$experiment"
else
  config="$root/config/experiments/$experiment.toml"
fi
if [ ! -f "$config" ]; then
  echo "run_hil.sh: no experiment '$experiment' ($config); available:" >&2
  ls "$root/config/experiments" | sed 's/\.toml$//; s/^/  /' >&2
  exit 2
fi
name="$(basename "$config" .toml)"
[ -n "$out" ] || out="$root/runs/$(date +%Y%m%d-%H%M%S)-$name"
mkdir -p "$out"

if ((build)) || [ ! -x "$root/build/bin/plant_sim" ]; then
  "$root/scripts/setup.sh" >/dev/null
fi
bin="$root/build/bin"
# Debian's interpreter, which has the python3-numpy/matplotlib packages of setup.sh.
py=/usr/bin/python3
[ -x "$py" ] || py=python3

plant_pid=""
controller_pid=""
stop_both() {
  [ -n "$plant_pid" ] && kill -TERM "$plant_pid" 2>/dev/null || true
  [ -n "$controller_pid" ] && kill -TERM "$controller_pid" 2>/dev/null || true
}
trap 'echo "run_hil.sh: stopping" >&2; stop_both' INT TERM

"$bin/plant_sim" --config "$config" --out "$out" "${args[@]}" &
plant_pid=$!
"$bin/controller" --config "$config" --out "$out" "${args[@]}" &
controller_pid=$!

# Wait for the first to end. If it failed (an error or a signal), the other runs on for the
# grace period, so that its record shows the safe state, and is then stopped.
set +e
wait -n "$plant_pid" "$controller_pid"
first=$?
if [ "$first" -ne 0 ]; then
  sleep "$grace"
  stop_both
fi
wait "$plant_pid"; plant_rc=$?
wait "$controller_pid"; controller_rc=$?
set -e
rc=0
if [ "$plant_rc" -ne 0 ] || [ "$controller_rc" -ne 0 ]; then
  echo "run_hil.sh: plant_sim exited $plant_rc, controller exited $controller_rc (logs in $out)" >&2
  rc=1
fi

"$py" "$root/scripts/summarize.py" "$out" --plant-exit "$plant_rc" --controller-exit "$controller_rc" || rc=1
if ((plots)); then "$py" "$root/scripts/plot.py" "$out" || echo "run_hil.sh: plots failed" >&2; fi
echo "run folder: $out"
exit $rc
