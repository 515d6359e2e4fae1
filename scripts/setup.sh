#!/usr/bin/env bash
# Installs the Debian packages of scripts/packages.txt that are missing, then configures and
# builds into build/. Idempotent: a second run installs nothing and rebuilds only what changed;
# when nothing changed since the last (the stamps in build/.stamps) it returns at once.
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

# Stamps of what was checked last: when nothing changed, a start costs a few file reads, not a
# package check, a CMake configure and a build (a law's developer starts runs all day).
stamps="$root/build/.stamps"
# The package list and dpkg's database: the same pair means the same packages installed.
packages_key() { echo "$(cat scripts/packages.txt /var/lib/dpkg/status 2>/dev/null | md5sum | cut -d' ' -f1) bench=$bench"; }
# The build's inputs: any file of the tree (but run folders and builds) newer than the last
# build, or other build options, means a build.
werror=OFF
[ "${CI:-}" = "true" ] && werror=ON
build_key="Release werror=$werror"
up_to_date() {  # $1: stamp file, $2: its expected content
  [ -f "$1" ] && [ "$(cat "$1")" = "$2" ]
}
tree_changed_since() {  # $1: stamp file
  [ -n "$(find . -mindepth 1 \( -path './build*' -o -path ./runs -o -path ./.git -o -name __pycache__ \) \
            -prune -o -newer "$1" -print -quit 2>/dev/null)" ]
}
if up_to_date "$stamps/packages" "$(packages_key)" &&
   { ((build == 0)) || { up_to_date "$stamps/build" "$build_key" && ! tree_changed_since "$stamps/build" &&
                         [ -x build/bin/plant_sim ]; }; }; then
  exit 0
fi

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

mkdir -p "$stamps"
# Written after the install, so that dpkg's database is the one the check saw.
packages_key > "$stamps/packages"

if ((build)); then
  # The stamp is written before the build and moved into place after it (mv keeps its time):
  # a file edited during the build is newer than it, and seen next time.
  echo "$build_key" > "$stamps/build.next"
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DHIL_WERROR="$werror" >/dev/null
  cmake --build build -j"$(nproc)"
  mv "$stamps/build.next" "$stamps/build"
fi
