#!/usr/bin/env bash
# Runs the paper's experiments on the rig and writes report/paper_vs_rig.md, the paper's numbers
# beside the rig's, with the figures:
#   timing (Sec. 5.2, Fig. 5-6)           scripts/timing_test.sh, rig loop beside cyclictest
#   identification (Sec. 5.3, Table 2,    constant and varying load, the paper's single tone,
#     Fig. 9-10)                            the two-tone excitation, the paper's backward difference
#   PID, backstepping Tables 4 and 5      tracking x_d = 0.05 sin(pi t) m with theta as identified
#     (Sec. 5.4, Fig. 11-13)
#   adaptive loop (Sec. 5.1, Steps 1-4)   from theta 30 % off
# Accuracy runs are lock-step (deterministic, seed 42); backstepping, the adaptive loop and
# identification are also run in real time, both processes pinned, and set beside lock-step
# (the section "Real time against lock-step"; its targets are printed at the end), the
# identification against lock-step over 10 seeds (config/sweeps/realtime_references.toml).
#
#   scripts/reproduce_paper.sh [--timing-duration S] [--out DIR] [--no-build]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
tdur=20
out="$root/runs/$(date +%Y%m%d-%H%M%S)-paper"
build=1
while (($#)); do
  case "$1" in
    --timing-duration) tdur="$2"; shift ;;
    --out) out="$2"; shift ;;
    --no-build) build=0 ;;
    -h|--help) sed -n '2,/^set /p' "$0" | grep '^#' | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "reproduce_paper.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
  shift
done
((build)) && "$root/scripts/setup.sh" >/dev/null
mkdir -p "$out"
run() {  # name experiment [args...]
  local name="$1" exp="$2"
  shift 2
  echo "== $name"
  "$root/scripts/run_hil.sh" "$exp" --no-build --out "$out/$name" "$@" | grep -v '^run folder'
}
py=/usr/bin/python3
[ -x "$py" ] || py=python3

"$root/scripts/timing_test.sh" --no-build --duration "$tdur" --out "$out/timing"
run ident_const identification --lockstep
run ident_varying identification_varying_load --lockstep
run ident_two_tone identification_two_tone --lockstep
run ident_paper_method identification --lockstep --set 'controller.identification.method="backward_difference"'

# Backstepping and PID use the theta identified with the two-tone excitation.
mapfile -t theta < <("$py" - "$out/ident_two_tone/summary.json" <<'PYEOF'
import json, sys
for k, v in json.load(open(sys.argv[1]))["theta_estimate"].items():
    print(f"controller.theta_initial.{k}={v!r}")
PYEOF
)
theta_sets=()
for t in "${theta[@]}"; do theta_sets+=(--set "$t"); done
run pid pid --lockstep "${theta_sets[@]}"
run backstepping_table4 backstepping_table4 --lockstep "${theta_sets[@]}"
run backstepping_table5 backstepping_table5 --lockstep "${theta_sets[@]}"
run adaptive adaptive --lockstep
# Lock-step models the free clocks' drift too: the references of the real-time runs at 100 ppm.
run backstepping_table5_100ppm backstepping_table5 --lockstep "${theta_sets[@]}" --set wire.clock_error_ppm=100
run ident_const_100ppm identification --lockstep --set wire.clock_error_ppm=100
run ident_two_tone_100ppm identification_two_tone --lockstep --set wire.clock_error_ppm=100
run backstepping_table5_realtime backstepping_table5 "${theta_sets[@]}"
run backstepping_table5_realtime_100ppm backstepping_table5 "${theta_sets[@]}" --set wire.clock_error_ppm=100
run adaptive_realtime adaptive
# Identification on free clocks with drift, against its lock-step runs at 100 ppm above.
run ident_const_realtime identification --set wire.clock_error_ppm=100
run ident_two_tone_realtime identification_two_tone --set wire.clock_error_ppm=100
# The identification runs' lock-step references over 10 seeds (a real-time run's noise is
# another draw after its first stall).
echo "== seeds"
"$root/scripts/sweep.sh" "$root/config/sweeps/realtime_references.toml" --out "$out/seeds" --no-plots |
  tail -1

"$py" "$root/scripts/report.py" "$out" "$root/report"
echo "report: $root/report/paper_vs_rig.md"
