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
cd "$root/build"
ctest --output-on-failure --timeout 600 "$@"
