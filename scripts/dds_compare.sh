#!/usr/bin/env bash
# The rig over DDS against the virtual wire, in the same conditions: backstepping_table5 in real
# time, alternating a run on the virtual wire and one over DDS across two network namespaces
# (run_hil.sh --netns; needs root), PAIRS times; prints each pair's steady tracking outside stall
# windows (median |e| and RMS) and their ratios. The issue's target: RMS within 2x.
#
#   scripts/dds_compare.sh [--pairs N] [--duration S]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
pairs=4
duration=8
while (($#)); do
  case "$1" in
    --pairs) pairs="$2"; shift ;;
    --duration) duration="$2"; shift ;;
    -h|--help) sed -n '2,/^set /p' "$0" | grep '^#' | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "dds_compare.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
  shift
done
"$root/scripts/setup.sh" >/dev/null
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
for i in $(seq "$pairs"); do
  "$root/scripts/run_hil.sh" backstepping_table5 --duration "$duration" --no-build --no-plots \
    --out "$tmp/virtual$i" --set "rig.instance=\"cmp-$$\"" >/dev/null
  "$root/scripts/run_hil.sh" backstepping_table5 --netns --duration "$duration" --no-build --no-plots \
    --out "$tmp/dds$i" --set "rig.instance=\"cmp-$$\"" >/dev/null
done
/usr/bin/python3 - "$tmp" "$pairs" <<'PY'
import json, os, sys
tmp, pairs = sys.argv[1], int(sys.argv[2])
for i in range(1, pairs + 1):
    t = {k: json.load(open(os.path.join(tmp, f"{k}{i}", "summary.json")))["tracking"] for k in ("virtual", "dds")}
    f = {k: v["steady_stall_free_fraction"] or 0.0 for k, v in t.items()}
    med = {k: v["steady_stall_free_p50_abs_error_m"] for k, v in t.items()}
    rms = {k: v["steady_stall_free_rms_error_m"] for k, v in t.items()}
    ok = all(x >= 0.25 for x in f.values()) and all(med.values()) and all(rms.values())
    line = (f"pair {i}: stall-free {f['virtual']:.2f} / {f['dds']:.2f}; ")
    if ok:
        line += (f"median |e| {med['virtual'] * 1e3:.4f} / {med['dds'] * 1e3:.4f} mm ({med['dds'] / med['virtual']:.2f}x), "
                 f"rms {rms['virtual'] * 1e3:.4f} / {rms['dds'] * 1e3:.4f} mm ({rms['dds'] / rms['virtual']:.2f}x)")
    else:
        line += "too few stall-free samples to compare"
    print(line)
PY
