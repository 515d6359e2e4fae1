#!/usr/bin/env bash
# A sweep's speed beside the lock-step speed, in the same minutes: ROUNDS times, the lock-step
# figure (scripts/lockstep_speed.sh, 3 runs) and then N cases of 20 s of
# config/sweeps/backstepping_seeds.toml from scratch on the worker pairs; each round prints the
# sweep's wall time, its simulated seconds per wall second and their ratio to the lock-step
# speed, and the per-case overhead left (wall time less the cases' loops, per case).
#
#   scripts/sweep_speed.sh [--cases N] [--rounds R]      (default 100 cases, 2 rounds)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cases=100
rounds=2
while (($#)); do
  case "$1" in
    --cases) cases="$2"; shift ;;
    --rounds) rounds="$2"; shift ;;
    -h|--help) sed -n '2,/^set /p' "$0" | grep '^#' | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "sweep_speed.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
  shift
done
"$root/scripts/setup.sh" >/dev/null
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
for r in $(seq "$rounds"); do
  speed="$("$root/scripts/lockstep_speed.sh" --runs 3 --no-bench | tee "$tmp/lockstep$r.txt" |
           awk '/^lock-step speed/ {sub("x", "", $6); print $6}')"
  grep -E "cache-line|^lock-step" "$tmp/lockstep$r.txt" | sed "s/^/round $r: /"
  "$root/scripts/sweep.sh" "$root/config/sweeps/backstepping_seeds.toml" --fresh --no-plots \
    --limit "$cases" --out "$tmp/sweep$r" >/dev/null 2>"$tmp/sweep$r.err"
  /usr/bin/python3 - "$tmp/sweep$r" "$speed" "$r" <<'PY'
import glob, json, os, sys
folder, lockstep, r = sys.argv[1], float(sys.argv[2]), sys.argv[3]
s = json.load(open(os.path.join(folder, "sweep.json")))
loops = [json.load(open(p)).get("loop_wall_s") or 0.0 for p in glob.glob(os.path.join(folder, "cases", "*", "case.json"))]
n, wall = s["cases"], s["wall_s"]
sim = 20.0 * n
print(f"round {r}: {n} cases of 20 s in {wall:.2f} s: {sim / wall:.0f} simulated s per wall s, "
      f"{sim / wall / lockstep:.2f} of the lock-step speed ({lockstep:.0f}x); loops {sum(loops):.2f} s, "
      f"the rest {(wall - sum(loops)) / n * 1e3:.1f} ms a case; {s['failed']} failed")
PY
done
