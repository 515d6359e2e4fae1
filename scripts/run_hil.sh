#!/usr/bin/env bash
# Runs one HIL experiment: plant_sim and controller, each pinned to its own core (rig.plant_core,
# rig.controller_core), joined by the virtual wire (or DAQ cards, wire.kind = "comedi").
#
#   scripts/run_hil.sh [EXPERIMENT|FILE.toml] [--lockstep] [--duration S] [--out DIR]
#                      [--set key=value]... [--no-plots] [--no-build] [--grace S]
#                      [--netns] [--role plant|controller]
#
# --netns: two network namespaces joined by a veth pair, plant_sim in one and controller in the
# other, over DDS (wire.kind = "dds" on the veth interfaces); removed at the end, also after
# Ctrl-C or a crash (needs root). --role: only that process, for a rig of two hosts (each runs
# its own with the same experiment file; [wire.dds] names the interface and peers).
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
lockstep=0
out=""
plots=1
build=1
grace=0.5
netns=0
role=""
while (($#)); do
  case "$1" in
    --lockstep) args+=(--lockstep); lockstep=1 ;;
    --duration) args+=(--duration "$2"); shift ;;
    --out) out="$2"; shift ;;
    --set) args+=(--set "$2"); shift ;;
    --no-plots) plots=0 ;;
    --no-build) build=0 ;;
    --grace) grace="$2"; shift ;;
    --netns) netns=1 ;;
    --role) role="$2"; shift
            [[ "$role" == plant || "$role" == controller ]] || { echo "run_hil.sh: --role plant or controller" >&2; exit 2; } ;;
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

# Two namespaces joined by a veth pair; the addresses are private to the pair.
plant_exec=()
controller_exec=()
plant_args=()
controller_args=()
if ((netns)); then
  tag="hil$$"
  ns_plant="${tag}p" ns_ctrl="${tag}c"
  remove_netns() { ip netns del "$ns_plant" 2>/dev/null || true; ip netns del "$ns_ctrl" 2>/dev/null || true; }
  trap remove_netns EXIT
  if ! ip netns add "$ns_plant" 2>/dev/null || ! ip netns add "$ns_ctrl"; then
    echo "run_hil.sh: --netns needs root (ip netns add failed)" >&2
    exit 2
  fi
  ip link add "${tag}a" type veth peer name "${tag}b"
  ip link set "${tag}a" netns "$ns_plant"
  ip link set "${tag}b" netns "$ns_ctrl"
  ip -n "$ns_plant" addr add 10.231.0.1/24 dev "${tag}a"
  ip -n "$ns_ctrl" addr add 10.231.0.2/24 dev "${tag}b"
  for ns in "$ns_plant" "$ns_ctrl"; do ip -n "$ns" link set lo up; done
  ip -n "$ns_plant" link set "${tag}a" up
  ip -n "$ns_ctrl" link set "${tag}b" up
  plant_exec=(ip netns exec "$ns_plant")
  controller_exec=(ip netns exec "$ns_ctrl")
  # The one-way latency the controller compensates: the veth pair's p50 measured here with
  # scripts/dds_bench.sh (docs/benchmarks.md); a --set of the caller's wins.
  netns_args=(--set wire.kind=dds --set wire.sensor_delay_us=200 --set wire.command_delay_us=200)
  plant_args=("${netns_args[@]}" --set "wire.dds.interface=\"${tag}a\"" --set 'wire.dds.peers=["10.231.0.2"]')
  controller_args=("${netns_args[@]}" --set "wire.dds.interface=\"${tag}b\"" --set 'wire.dds.peers=["10.231.0.1"]')
fi

plant_pid=""
controller_pid=""
stop_both() {
  [ -n "$plant_pid" ] && kill -TERM "$plant_pid" 2>/dev/null || true
  [ -n "$controller_pid" ] && kill -TERM "$controller_pid" 2>/dev/null || true
}
trap 'echo "run_hil.sh: stopping" >&2; stop_both' INT TERM

if [ "$role" != controller ]; then
  "${plant_exec[@]}" "$bin/plant_sim" --config "$config" --out "$out" "${plant_args[@]}" "${args[@]}" &
  plant_pid=$!
fi
if [ "$role" != plant ]; then
  "${controller_exec[@]}" "$bin/controller" --config "$config" --out "$out" "${controller_args[@]}" "${args[@]}" &
  controller_pid=$!
fi
if [ -n "$role" ]; then  # one host's half of a two-host rig: its process's record only
  set +e
  wait "${plant_pid}${controller_pid}"
  rc=$?
  set -e
  echo "run folder: $out ($role only; its summary is ${role}_summary.json)"
  exit $rc
fi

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
  # Each process's own reason, once (its first error line; events.log repeats them).
  for r in plant controller; do
    rc_of="${r}_rc"
    [ "${!rc_of}" -ne 0 ] || continue
    reason=$(grep -m1 '] error: ' "$out/$r.log" 2>/dev/null | sed 's/.*] error: //' || true)
    echo "run_hil.sh: ${r/plant/plant_sim} exited ${!rc_of}${reason:+: $reason}" >&2
  done
  echo "run_hil.sh: logs in $out" >&2
  rc=1
fi

asked=(--experiment-file "$config")
if ((lockstep)); then asked+=(--lockstep); fi
"$py" "$root/scripts/summarize.py" "$out" --plant-exit "$plant_rc" --controller-exit "$controller_rc" \
  "${asked[@]}" || rc=1
if ((plots)); then "$py" "$root/scripts/plot.py" "$out" || echo "run_hil.sh: plots failed" >&2; fi
echo "run folder: $out"
exit $rc
