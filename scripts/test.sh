#!/usr/bin/env bash
# Set-up (packages, build), then every test through ctest. The exit code is ctest's.
# Extra arguments go to ctest, e.g. scripts/test.sh -L unit
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup.sh"
cd "$root/build"
ctest --output-on-failure --timeout 600 "$@"
