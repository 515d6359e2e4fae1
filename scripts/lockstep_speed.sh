#!/usr/bin/env bash
# The lock-step speed figure: runs the identification experiment in lock-step RUNS times
# (default 5, 60 s of 1 kHz each) and prints the wall time of the plant's loop (its summary's
# loop_wall_s), the speed against real time and the time per sample: each run and the median.
# Beside it, the per-step costs of the plant and the controller (bench_step), and before and
# after the runs the round trip of one cache line between the two cores (shm_bench --quick):
# the VM moves that floor between about 0.13 and 0.4 us, and the lock-step speed with it.
#
# --fmu: each run is followed by the same run on the rig's cylinder as an FMU
# (ehs_cylinder.fmu, plant.model = "fmu"), and the two medians and their ratio are printed.
#
# --set key=value: passed to every run (e.g. --set plant.substeps=1: the plant's RK4 at one
# step a period, against the experiment's own 4).
#
#   scripts/lockstep_speed.sh [--runs N] [--duration S] [--no-bench] [--fmu] [--set K=V]...
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
runs=5
duration=60
bench=1
fmu=0
sets=()
while (($#)); do
  case "$1" in
    --runs) runs="$2"; shift ;;
    --duration) duration="$2"; shift ;;
    --no-bench) bench=0 ;;
    --fmu) fmu=1 ;;
    --set) sets+=(--set "$2"); shift ;;
    -h|--help) sed -n '2,/^set /p' "$0" | grep '^#' | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "lockstep_speed.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
  shift
done
"$root/scripts/setup.sh" >/dev/null
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
cache_line_floor() {
  "$root/build/bin/shm_bench" --quick 2>/dev/null |
    awk -v when="$1" '/^cache_line/ {print "cache-line round trip between the cores " when ": p50 " $7 " us"}'
}
cache_line_floor "before the runs"
fmu_sets=(--set 'plant.model="fmu"' --set "plant.fmu.path=\"$root/build/fmus/ehs_cylinder.fmu\""
          --set plant.fmu.rig_parameters=true)
for i in $(seq "$runs"); do
  "$root/scripts/run_hil.sh" identification --lockstep --duration "$duration" --no-build \
    --no-plots --out "$tmp/run$i" --set "rig.instance=\"speed-$$\"" "${sets[@]}" >/dev/null
  if ((fmu)); then
    "$root/scripts/run_hil.sh" identification --lockstep --duration "$duration" --no-build \
      --no-plots --out "$tmp/fmu$i" --set "rig.instance=\"speed-$$\"" "${fmu_sets[@]}" "${sets[@]}" >/dev/null
  fi
done
/usr/bin/python3 - "$tmp" "$runs" "$duration" "$fmu" <<'PY'
import json, os, statistics, sys
tmp, runs, duration, fmu = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), sys.argv[4] == "1"
medians = {}
for kind in ("run", "fmu") if fmu else ("run",):
    walls = []
    label = "ehs_cylinder.fmu" if kind == "fmu" else "built-in plant"
    for i in range(1, runs + 1):
        p = json.load(open(os.path.join(tmp, f"{kind}{i}", "plant_summary.json")))
        c = json.load(open(os.path.join(tmp, f"{kind}{i}", "controller_summary.json")))
        w = p["loop_wall_s"]
        walls.append(w)
        print(f"{label} run {i}: {duration:g} s of 1 kHz in {w:.4f} s: {duration / w:6.0f}x real time, "
              f"{w / (duration * 1000) * 1e6:.2f} us per sample (plant cycle {p['timing']['exec_mean_us']:.2f} us, "
              f"controller cycle {c['timing']['exec_mean_us']:.2f} us)")
    m = statistics.median(walls)
    medians[kind] = m
    print(f"lock-step speed ({label}): median {duration / m:.0f}x real time, "
          f"{m / (duration * 1000) * 1e6:.2f} us per sample ({runs} runs of {duration:g} s, identification)")
if fmu:
    print(f"the FMU plant's lock-step speed against the built-in plant's, same minutes: "
          f"{medians['run'] / medians['fmu']:.2f}x")
PY
cache_line_floor "after the runs"
if ((bench)); then
  "$root/build/bin/bench_step" --benchmark_min_time=0.2 2>/dev/null | grep -E "^BM_" |
    sed 's/^/per-step cost: /'
fi
