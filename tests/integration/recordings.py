"""Reading the rig's recordings for the tests, with readers the rig did not write: MCAP files
through @mcap/core (tests/node/read_mcap.js, run by Node.js), HDF5 files through h5py. The
comparisons with the CSV of the same run: a float the CSV printed must read back to
those same characters from the recording's double; an integer must be the same number."""
import json
import math
import os
import subprocess

from hil_rig import ROOT

NODE_DIR = os.environ.get("HIL_NODE_DIR", os.path.join(ROOT, "build", "node"))
READ_MCAP = os.path.join(ROOT, "tests", "node", "read_mcap.js")


def read_mcap(path, stream=False):
    env = dict(os.environ, NODE_PATH=os.path.join(NODE_DIR, "node_modules"))
    cmd = ["node", READ_MCAP] + (["--stream"] if stream else []) + [path]
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)
    if p.returncode != 0:
        raise AssertionError(f"read_mcap.js {path}: exit {p.returncode}: {p.stderr}")
    return json.loads(p.stdout)


def mcap_columns(data):
    """{column: [values]} of every CDR channel, and {column: unit}."""
    columns, units = {}, {}
    for ch in data["channels"].values():
        for i, f in enumerate(ch["fields"]):
            columns[f["name"]] = [row[i] for row in ch["rows"]]
            units[f["name"]] = f["unit"]
    return columns, units


def as_csv_text(value, csv_text):
    """The recording's value as the CSV's text when the two are the same number (bit for bit),
    else its own text; an integer as is."""
    if isinstance(value, str):  # a 64-bit integer, exact, or a NaN or infinity by name
        return value
    if isinstance(value, float) and not math.isfinite(value):
        sign = "-" if math.copysign(1.0, value) < 0 else ""
        return sign + ("nan" if math.isnan(value) else "inf")
    if isinstance(value, int):
        return str(value)
    # The CSV prints every double as the shortest decimal that reads back to it: the value
    # agrees where the text reads back to it exactly.
    try:
        return csv_text if float(csv_text) == value else repr(value)
    except ValueError:
        return repr(value)


def mismatches(csv_rows, columns, limit=5):
    """The first few (row, column, csv, recording) that differ; [] when every value agrees."""
    bad = []
    for name in csv_rows[0].keys():
        if name not in columns:
            bad.append((None, name, "in the CSV", "not in the recording"))
            continue
        values = columns[name]
        if len(values) != len(csv_rows):
            bad.append((None, name, f"{len(csv_rows)} rows", f"{len(values)} values"))
            continue
        for k, (row, v) in enumerate(zip(csv_rows, values)):
            if as_csv_text(v, row[name]) != row[name]:
                bad.append((k, name, row[name], v))
                break
        if len(bad) >= limit:
            break
    return bad
