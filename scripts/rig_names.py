"""The names the rig's C++ defines once: theta's (core/theta.hpp) and the controller's phases
(controller/law.hpp), as the build wrote them into share/ehs_hil/names.json (tools/rig_names)."""
import json
import os

_ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
_BIN = os.environ.get("HIL_BIN_DIR", os.path.join(_ROOT, "build", "bin"))
PATH = os.path.join(os.path.dirname(_BIN), "share", "ehs_hil", "names.json")

try:
    with open(PATH) as _f:
        _names = json.load(_f)
except OSError as e:
    raise SystemExit(f"{PATH}: {e.strerror} (build the rig first: scripts/setup.sh)") from None

THETA = list(_names["theta"])       # theta21 .. theta42, in the estimator's order
PHASE = dict(_names["phases"])      # controller.csv's phase column: name -> number
PHASE_NAME = {v: k for k, v in PHASE.items()}
