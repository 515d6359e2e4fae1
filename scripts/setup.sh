#!/usr/bin/env bash
# Installs the Debian packages of scripts/packages.txt that are missing, then configures and
# builds into build/. Idempotent: a second run installs nothing and rebuilds only what changed.
# Options: --no-build (packages only), --bench (also iceoryx, a baseline of shm_bench).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

build=1
bench=0
for arg in "$@"; do
  case "$arg" in
    --no-build) build=0 ;;
    --bench) bench=1 ;;
    *) echo "setup.sh: unknown option '$arg'" >&2; exit 2 ;;
  esac
done

# One package a line; "bench:" marks the packages of --bench.
mapfile -t wanted < <(grep -v '^\s*#' scripts/packages.txt | grep -v '^bench:' | sed 's/\s//g' | grep -v '^$')
if ((bench)); then
  mapfile -t extra < <(grep '^bench:' scripts/packages.txt | sed 's/^bench://; s/\s//g')
  wanted+=("${extra[@]}")
fi
missing=()
for p in "${wanted[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup.sh: installing ${missing[*]}"
  sudo_cmd=()
  [ "$(id -u)" -ne 0 ] && sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

if ((build)); then
  werror=OFF
  [ "${CI:-}" = "true" ] && werror=ON
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DHIL_WERROR="$werror" >/dev/null
  cmake --build build -j"$(nproc)"
fi
