#!/usr/bin/env bash
# The latency of a 64-byte sample over Cyclone DDS with the rig's QoS (best effort, keep-last 1):
# one-way and round trip, p50/p99/p99.9, on loopback and (as root) across a veth pair between two
# network namespaces; in the same run Cyclone's own ddsperf ping/pong (best effort, 64 bytes) as
# the anchor, and shm_bench's shared-memory channels.
#
#   scripts/dds_bench.sh [--count N]
#
# ddsperf prints, per second, percentiles of half the round trip; the table gives the median of
# those over the run, beside half our round trip.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
count=5000
while (($#)); do
  case "$1" in
    --count) count="$2"; shift ;;
    -h|--help) sed -n '2,/^set /p' "$0" | grep '^#' | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "dds_bench.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
  shift
done
"$root/scripts/setup.sh" >/dev/null
bin="$root/build/bin"
[ -x "$bin/dds_bench" ] || { echo "dds_bench.sh: built without Cyclone DDS (cyclonedds-dev)" >&2; exit 2; }
command -v ddsperf >/dev/null || { echo "dds_bench.sh: ddsperf missing (cyclonedds-tools)" >&2; exit 2; }
secs=$(( count / 1000 + 3 ))

ours() {  # $1: prefix for the pong (a namespace exec or nothing), $2: for the ping, $3/$4: options
  $1 "$bin/dds_bench" pong --seconds $((secs + 4)) $3 &
  local pong=$!
  sleep 0.5
  $2 "$bin/dds_bench" ping --count "$count" $4
  wait $pong
}
theirs() {
  $1 timeout $((secs + 6)) ddsperf -u -D $((secs + 3)) pong waitset >/dev/null 2>&1 &
  local pong=$!
  sleep 0.3
  $2 timeout $((secs + 4)) ddsperf -u -D "$secs" ping 1000Hz size 64 waitset 2>&1 |
    python3 -c '
import re, statistics, sys
p50, p99 = [], []
for line in sys.stdin:
    m = re.search(r"size 64 .* 50% ([0-9.]+)us .* 99% ([0-9.]+)us", line)
    if m:
        p50.append(float(m.group(1))); p99.append(float(m.group(2)))
print("{\"half_round_trip_us\":{\"p50\":%.1f,\"p99\":%.1f},\"seconds\":%d}" % (
    statistics.median(p50) if p50 else 0, statistics.median(p99) if p99 else 0, len(p50)))'
  wait $pong || true
}

echo "== loopback (one host) =="
echo "ours:    $(ours "" "" "" "")"
echo "ddsperf: $(theirs "" "")"
if [ "$(id -u)" = 0 ] && ip netns add hilbench$$a 2>/dev/null; then
  a=hilbench$$a b=hilbench$$b
  trap 'ip netns del $a 2>/dev/null || true; ip netns del $b 2>/dev/null || true' EXIT
  ip netns add $b
  ip link add hb$$x type veth peer name hb$$y
  ip link set hb$$x netns $a; ip link set hb$$y netns $b
  ip -n $a addr add 10.233.0.1/24 dev hb$$x; ip -n $b addr add 10.233.0.2/24 dev hb$$y
  for ns in $a $b; do ip -n $ns link set lo up; done
  ip -n $a link set hb$$x up; ip -n $b link set hb$$y up
  echo "== veth pair (two namespaces) =="
  echo "ours:    $(ours "ip netns exec $b" "ip netns exec $a" "--interface hb$$y --peer 10.233.0.1" "--interface hb$$x --peer 10.233.0.2")"
  echo "ddsperf: $(theirs "ip netns exec $b" "ip netns exec $a")"
else
  echo "(the veth pair needs root: skipped)"
fi
echo "== shared memory (shm_bench, same run) =="
"$bin/shm_bench" 2>&1 | tail -n 12
