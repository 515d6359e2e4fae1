#!/usr/bin/env bash
# The live scope: a web server on 127.0.0.1 that shows a running rig (by instance name) in the
# browser, and the run folders in runs/. Start and stop it at any time: the rig never waits for
# it; it follows the rig when it stops and starts again. Its console changes the running rig
# (gains, reference, load, noise, sensor faults); beyond localhost (--listen ADDR) a change
# needs the token it prints at start.
#
#   scripts/scope.sh [--instance NAME] [--port P] [--listen ADDR]
#
# Then open http://127.0.0.1:8080/ (or the port given); ?run=<folder> opens a finished run.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup.sh" >/dev/null
exec "$root/build/bin/scope_server" --www "$root/scope/www" --runs "$root/runs" "$@"
