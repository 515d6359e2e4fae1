#!/usr/bin/env bash
# The paper's timer experiment (Sec. 5.2, Fig. 5-6: a 1 ms period, max error 50 us on
# PREEMPT_RT) with the rig's own loop - plant_sim's absolute-deadline loop under SCHED_FIFO,
# pinned, memory locked, cpu_dma_latency held - and, on the same core in the same script,
# cyclictest from rt-tests with the same settings. Prints both side by side and writes a
# histogram plot.
#
#   scripts/timing_test.sh [--duration S] [--core N] [--out DIR] [--no-build]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
duration=30
core=1
out=""
build=1
while (($#)); do
  case "$1" in
    --duration) duration="$2"; shift ;;
    --core) core="$2"; shift ;;
    --out) out="$2"; shift ;;
    --no-build) build=0 ;;
    -h|--help) sed -n '2,/^set /p' "$0" | grep '^#' | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "timing_test.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
  shift
done
[ -n "$out" ] || out="$root/runs/$(date +%Y%m%d-%H%M%S)-timing"
mkdir -p "$out"
((build)) && "$root/scripts/setup.sh" >/dev/null
other=$(( core == 0 ? 1 : 0 ))

echo "rig loop: plant_sim, 1 ms, core $core, ${duration} s ..."
# The plant alone: with no controller it holds the valve centred; its loop timing is the figure.
"$root/build/bin/plant_sim" --config "$root/config/experiments/identification.toml" --out "$out/rig" \
  --set "experiment.duration_s=$duration" --set "rig.plant_core=$core" \
  --set "rig.controller_core=$other" --set "rig.instance=\"timing-$$\"" 2>/dev/null

echo "cyclictest: 1 ms, SCHED_FIFO 80, core $core, ${duration} s ..."
cyclictest -m -q -p 80 -i 1000 -a "$core" -t 1 -D "$duration" -h 5000 \
  --histfile="$out/cyclictest.hist" > "$out/cyclictest.txt" 2>&1 || {
  echo "timing_test.sh: cyclictest failed:"; cat "$out/cyclictest.txt"; exit 1; }

py=/usr/bin/python3
[ -x "$py" ] || py=python3
"$py" "$root/scripts/timing_compare.py" "$out"
