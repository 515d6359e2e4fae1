#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) in build-fuzz/ and runs each for a
# bounded number of inputs. The test suite runs a short pass; for a longer campaign:
#   scripts/fuzz.sh --runs 0 --time 600        (0 runs = unbounded, stopped by --time seconds)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
runs=2000
time_s=0
while (($#)); do
  case "$1" in
    --runs) runs="$2"; shift ;;
    --time) time_s="$2"; shift ;;
    *) echo "fuzz.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
  shift
done
build="$root/build-fuzz"
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$root" -B "$build" -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHIL_FUZZ=ON -DHIL_BUILD_TESTS=OFF -DHIL_BUILD_BENCH=OFF >/dev/null
fi
cmake --build "$build" -j"$(nproc)" --target fuzz_config fuzz_shm_header fuzz_recording >/dev/null
corpus="$build/corpus"
mkdir -p "$corpus/config" "$corpus/shm" "$corpus/recording"
# The recording readers start from a client's subscribe (the MCAP side finds its records).
echo '{"op":"subscribe","subscriptions":[{"id":1,"channelId":2}]}' > "$corpus/recording/subscribe.json"
# Seeds: the shipped experiments (with an override line) and a valid wire header.
for f in "$root"/config/experiments/*.toml; do
  { echo "controller.pid.kp=900"; grep -v plant_file "$f" | grep -v '^\[experiment\]$'; } > "$corpus/config/$(basename "$f")"
done
args=(-runs="$runs")
((time_s > 0)) && args+=(-max_total_time="$time_s")
export ASAN_OPTIONS=detect_leaks=0
"$build/bin/fuzz_config" "${args[@]}" -max_len=8192 "$corpus/config"
"$build/bin/fuzz_shm_header" "${args[@]}" -max_len=70000 "$corpus/shm"
"$build/bin/fuzz_recording" "${args[@]}" -max_len=65536 "$corpus/recording"
echo "fuzz.sh: no crash in ${runs} runs per target"
