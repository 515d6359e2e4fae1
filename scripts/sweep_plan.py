#!/usr/bin/python3
"""A sweep's plan: the sweep file read and checked, its axes, and the cases they make."""
import itertools
import json
import math
import os
import random
import subprocess
import sys
import tomllib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import summarize  # noqa: E402


ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.environ.get("HIL_BIN_DIR", os.path.join(ROOT, "build", "bin"))
THETA = summarize.THETA
DEFAULT_FIGURES = ["tracking.steady_rms_error_m", "tracking.steady_max_abs_error_m",
                   "command.steady_max_abs_ma"]




class SweepError(Exception):
    pass


# ---- the sweep file ------------------------------------------------------------------------

def load_sweep(path):
    try:
        with open(path, "rb") as f:
            doc = tomllib.load(f)
    except FileNotFoundError:
        raise SweepError(f"{path}: no such sweep file")
    except tomllib.TOMLDecodeError as e:
        raise SweepError(f"{path}: {e}")
    sw = doc.get("sweep")
    if not isinstance(sw, dict):
        raise SweepError(f"{path}: no [sweep] section")
    known = {"name", "description", "experiment", "duration_s", "seed", "figures", "group_by",
             "set", "zip", "diverged_if"}
    for k in sw:
        if k not in known:
            raise SweepError(f"{path}: unknown key 'sweep.{k}' (known: {', '.join(sorted(known))})")
    for k in ("name", "experiment"):
        if not isinstance(sw.get(k), str) or not sw[k]:
            raise SweepError(f"{path}: key 'sweep.{k}': a non-empty string is required")
    vary = doc.get("vary", [])
    if not isinstance(vary, list) or not vary:
        raise SweepError(f"{path}: at least one [[vary]] entry is required")
    for k in doc:
        if k not in ("sweep", "vary"):
            raise SweepError(f"{path}: unknown section '{k}'")
    sw["vary"] = vary
    sw["_dir"] = os.path.dirname(os.path.abspath(path))
    sw["_path"] = path
    return sw


def experiment_path(sw, name):
    if name.endswith(".toml"):
        p = name if os.path.isabs(name) else os.path.join(sw["_dir"], name)
    else:
        p = os.path.join(ROOT, "config", "experiments", name + ".toml")
    if not os.path.isfile(p):
        raise SweepError(f"{sw['_path']}: experiment '{name}': no such file {p}")
    return p


def lookup(doc, key):
    node = doc
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def nominal(sw, exp_file, key):
    """The experiment's own value of key (plant keys also from its plant file)."""
    with open(exp_file, "rb") as f:
        doc = tomllib.load(f)
    v = lookup(doc, key)
    if v is None and key.startswith("plant."):
        pf = lookup(doc, "experiment.plant_file")
        if pf:
            with open(os.path.join(os.path.dirname(exp_file), pf), "rb") as f:
                v = lookup(tomllib.load(f), key)
    if v is None:
        raise SweepError(f"{sw['_path']}: factors for '{key}': the experiment {exp_file} has no "
                         f"value to scale")
    return v


def axis_values(sw, i, entry, rng):
    where = f"{sw['_path']}: [[vary]] #{i + 1}"
    if not isinstance(entry, dict) or not isinstance(entry.get("key"), str):
        raise SweepError(f"{where}: key = \"section.name\" is required")
    key = entry["key"]
    kinds = [k for k in ("values", "range", "factors", "random") if k in entry]
    unknown = [k for k in entry if k not in ("key", "values", "range", "factors", "random")]
    if unknown:
        raise SweepError(f"{where} ({key}): unknown key '{unknown[0]}'")
    if len(kinds) != 1:
        raise SweepError(f"{where} ({key}): exactly one of values, range, factors, random")
    kind = kinds[0]
    spec = entry[kind]
    if kind == "values":
        if not isinstance(spec, list) or not spec:
            raise SweepError(f"{where} ({key}): values must be a non-empty list")
        return key, list(spec), kind
    if kind == "factors":
        if not isinstance(spec, list) or not spec or not all(isinstance(v, (int, float)) for v in spec):
            raise SweepError(f"{where} ({key}): factors must be a non-empty list of numbers")
        return key, list(spec), kind
    if kind == "range":
        if not isinstance(spec, dict) or "from" not in spec or "to" not in spec:
            raise SweepError(f"{where} ({key}): range = {{from = A, to = B, step = S}}")
        a, b = spec["from"], spec["to"]
        if "count" in spec:
            n = spec["count"]
            if not isinstance(n, int) or n < 1:
                raise SweepError(f"{where} ({key}): range.count must be a positive integer")
            vals = [a + (b - a) * j / (n - 1) for j in range(n)] if n > 1 else [a]
        else:
            step = spec.get("step", 1)
            if not isinstance(step, (int, float)) or step <= 0:
                raise SweepError(f"{where} ({key}): range.step must be > 0")
            n = int(math.floor((b - a) / step + 1e-9)) + 1
            if n < 1:
                raise SweepError(f"{where} ({key}): range is empty (from > to)")
            vals = [a + j * step for j in range(n)]
            if all(isinstance(v, int) for v in (a, b, step)):
                vals = [int(v) for v in vals]
        return key, vals, kind
    # random
    if not isinstance(spec, dict) or not isinstance(spec.get("count"), int) or spec["count"] < 1:
        raise SweepError(f"{where} ({key}): random needs count = N (a positive integer)")
    dist = spec.get("distribution", "uniform")
    n = spec["count"]
    try:
        if dist == "uniform":
            vals = [rng.uniform(spec["low"], spec["high"]) for _ in range(n)]
        elif dist == "normal":
            vals = [rng.gauss(spec["mean"], spec["sd"]) for _ in range(n)]
        elif dist == "lognormal":
            vals = [spec["median"] * math.exp(rng.gauss(0.0, spec["sigma"])) for _ in range(n)]
        else:
            raise SweepError(f"{where} ({key}): distribution '{dist}' is not one of uniform, "
                             f"normal, lognormal")
    except KeyError as e:
        raise SweepError(f"{where} ({key}): {dist} needs {e.args[0]}")
    return key, [float(f"{v:.6g}") for v in vals], kind


def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def scaled(v, factor):
    if isinstance(v, list):
        return [x * factor for x in v]
    return v * factor


def plan_cases(sw):
    rng = random.Random(sw.get("seed", 1))
    axes = [axis_values(sw, i, e, rng) for i, e in enumerate(sw["vary"])]
    if sw.get("zip"):
        n = {len(v) for _, v, _ in axes}
        if len(n) != 1:
            raise SweepError(f"{sw['_path']}: zip = true needs lists of one length")
        combos = list(zip(*[v for _, v, _ in axes]))
    else:
        combos = list(itertools.product(*[v for _, v, _ in axes]))
    fixed = sw.get("set", [])
    if not isinstance(fixed, list) or not all(isinstance(s, str) for s in fixed):
        raise SweepError(f"{sw['_path']}: key 'sweep.set': a list of \"section.key=value\" strings")
    cases = []
    for idx, combo in enumerate(combos):
        params = {key: val for (key, _, _), val in zip(axes, combo)}
        exp = params.get("experiment", sw["experiment"])
        exp_file = experiment_path(sw, exp)
        sets = list(fixed)
        if "duration_s" in sw:
            sets.append(f"experiment.duration_s={toml_value(float(sw['duration_s']))}")
        prior = None
        for (key, _, kind), val in zip(axes, combo):
            if key == "experiment":
                continue
            if key == "theta_prior_error":
                prior = float(val)
                continue
            v = scaled(nominal(sw, exp_file, key), val) if kind == "factors" else val
            sets.append(f"{key}={toml_value(v)}")
        if prior is not None:
            true = plant_theta(exp_file, sets)
            for j, name in enumerate(THETA):
                sign = 1.0 if j % 2 == 0 else -1.0
                sets.append(f"controller.theta_initial.{name}={true[name] * (1.0 + sign * prior)!r}")
        cases.append({"case": idx, "params": params, "experiment_file": exp_file, "sets": sets})
    return [k for k, _, _ in axes], {k: kind for k, _, kind in axes}, cases


def plant_theta(exp_file, sets):
    cmd = [os.path.join(BIN, "plant_theta"), "--config", exp_file]
    for s in sets:
        cmd += ["--set", s]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise SweepError(r.stderr.strip())
    return json.loads(r.stdout)


# ---- running the cases ---------------------------------------------------------------------
