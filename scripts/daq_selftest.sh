#!/usr/bin/env bash
# DAQ loopback self-test: drives each analog output through a sweep and checks the matching
# input - gain, offset, noise in LSB, delay. On the virtual wire (the default) both directions
# are tested in one process; with wire.kind = "comedi" the card of --side is tested with a
# loopback cable from each output k to input k (not exercised here: this machine has no card).
#
#   scripts/daq_selftest.sh [EXPERIMENT|FILE.toml] [--side plant|controller] [--set key=value]...
#                           [--json FILE] [--no-build]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
experiment="backstepping_table5"
args=()
build=1
while (($#)); do
  case "$1" in
    --side|--set|--json|--levels|--repeats) args+=("$1" "$2"); shift ;;
    --no-build) build=0 ;;
    -h|--help) sed -n '2,/^set /p' "$0" | grep '^#' | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "daq_selftest.sh: unknown option '$1'" >&2; exit 2 ;;
    *) experiment="$1" ;;
  esac
  shift
done
config="$experiment"
[[ "$config" == *.toml ]] || config="$root/config/experiments/$experiment.toml"
if ((build)) || [ ! -x "$root/build/bin/daq_selftest" ]; then "$root/scripts/setup.sh" >/dev/null; fi
exec "$root/build/bin/daq_selftest" --config "$config" "${args[@]}"
