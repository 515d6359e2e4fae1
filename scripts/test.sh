#!/usr/bin/env bash
# Set-up (packages, build), the house format of the sources, then every test through ctest.
# The exit code is ctest's (1 if a source is not in the house format).
# Extra arguments go to ctest, e.g. scripts/test.sh -L unit
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup.sh"
# The house format (.clang-format) holds for every C and C++ file of the tree.
cd "$root"
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  mapfile -t sources < <(git ls-files '*.cpp' '*.hpp' '*.h' '*.c')
  unformatted=()
  for f in "${sources[@]}"; do
    clang-format --dry-run --Werror "$f" >/dev/null 2>&1 || unformatted+=("$f")
  done
  if ((${#unformatted[@]})); then
    echo "test.sh: not in the house format (clang-format -i FILE): ${unformatted[*]}" >&2
    exit 1
  fi
fi
# The readers that the rig did not write (tests/node/package.json: @mcap/core, the Foxglove
# WebSocket client), pinned by its lock file, installed into build/node from the npm registry.
node_dir="$root/build/node"
if ! cmp -s "$root/tests/node/package-lock.json" "$node_dir/package-lock.json" ||
   [ ! -d "$node_dir/node_modules" ]; then
  if ! command -v npm >/dev/null; then
    sudo_cmd=()
    [ "$(id -u)" -ne 0 ] && sudo_cmd=(sudo)
    DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends npm
  fi
  mkdir -p "$node_dir"
  cp "$root/tests/node/package.json" "$root/tests/node/package-lock.json" "$node_dir/"
  (cd "$node_dir" && npm ci --no-audit --no-fund --loglevel=error)
fi
cd "$root/build"
ctest --output-on-failure --timeout 600 "$@"
