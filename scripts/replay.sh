#!/usr/bin/env bash
# Replays a recording through a control law, offline, without the plant (docs/recordings.md):
#
#   scripts/replay.sh RECORDING LAW [--law-library LIB] [--config EXPERIMENT] [--set key=value]...
#                     [--out DIR] [--no-build]
#
# RECORDING: a run folder (its controller.mcap, controller.h5 or controller.csv), or one of those
# files, or a real rig's CSV in the layout of docs/recordings.md (then --config names the
# experiment whose signal table names its columns). LAW: one of the rig's laws (pid,
# backstepping, ...), a law of the laws folder, or a library's with --law-library.
# Writes DIR (default: replay-LAW beside the recording): replay.csv (per command: recorded_,
# replayed_, difference_; the phase; the law's own signals) and replay_summary.json.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if (($# < 2)); then
  sed -n '2,12p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2
  exit 2
fi
recording="$1"
law="$2"
shift 2
args=()
out=""
build=1
while (($#)); do
  case "$1" in
    --law-library|--config|--set) args+=("$1" "$2"); shift ;;
    --out) out="$2"; shift ;;
    --no-build) build=0 ;;
    *) echo "replay.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
  shift
done
if [ ! -e "$recording" ]; then
  echo "replay.sh: no recording '$recording'" >&2
  exit 2
fi
if [ -z "$out" ]; then
  if [ -d "$recording" ]; then out="$recording/replay-$law"; else out="$(dirname "$recording")/replay-$law"; fi
fi
if ((build)) || [ ! -x "$root/build/bin/replay" ]; then
  "$root/scripts/setup.sh" >/dev/null
fi
exec "$root/build/bin/replay" --recording "$recording" --law "$law" --out "$out" "${args[@]}"
