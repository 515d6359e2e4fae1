#!/usr/bin/env bash
# The paper's timer experiment (Sec. 5.2, Fig. 5-6: a 1 ms period, max error 50 us on
# PREEMPT_RT) with the rig's own loop - plant_sim's absolute-deadline loop under SCHED_FIFO,
# pinned, memory locked, cpu_dma_latency held - and, on the same core, cyclictest from rt-tests
# with the same settings. The two run interleaved in blocks (rig, cyclictest, rig, ...) so that
# both see the same weather of a shared machine; the pooled distributions are compared from all
# samples (overflows past the 5 ms histograms counted, not dropped). The rig sleeps through its
# whole period here (rig.spin_us = 0), as cyclictest does. Prints both side by side,
# writes timing.json and a histogram plot.
#
#   scripts/timing_test.sh [--duration S] [--block S] [--core N] [--out DIR] [--no-build]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
duration=30
block=5
core=1
out=""
build=1
while (($#)); do
  case "$1" in
    --duration) duration="$2"; shift ;;
    --block) block="$2"; shift ;;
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

blocks=$(( (duration + block - 1) / block ))
echo "rig loop (plant_sim) and cyclictest: 1 ms, SCHED_FIFO 80, core $core, $blocks blocks of ${block} s each ..."
for ((i = 1; i <= blocks; i++)); do
  # The plant alone: with no controller it holds the valve centred; its loop timing is the figure.
  "$root/build/bin/plant_sim" --config "$root/config/experiments/identification.toml" --out "$out/rig$i" \
    --set "experiment.duration_s=$block" --set "rig.plant_core=$core" \
    --set "rig.controller_core=$other" --set "rig.instance=\"timing-$$\"" \
    --set "rig.spin_us=0" 2>/dev/null
  cyclictest -m -q -p 80 -i 1000 -a "$core" -t 1 -D "$block" -h 5000 \
    --histfile="$out/cyclictest$i.hist" > "$out/cyclictest$i.txt" 2>&1 || {
    echo "timing_test.sh: cyclictest failed:"; cat "$out/cyclictest$i.txt"; exit 1; }
done

py=/usr/bin/python3
[ -x "$py" ] || py=python3
"$py" "$root/scripts/timing_compare.py" "$out"
