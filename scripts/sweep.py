#!/usr/bin/python3
"""Runs one experiment over many parameters and seeds, in lock-step, and tabulates the results.

usage: sweep.py SWEEP.toml [--out DIR] [--jobs N] [--fresh] [--no-plots] [--report FILE]
                [--keep-telemetry] [--limit N]

A sweep file names an experiment and what varies ([[vary]] entries, see config/sweeps/):
  values = [...]                          a list
  range = {from = A, to = B, step = S}    inclusive (or count = N instead of step)
  factors = [...]                         times the experiment's own value of the key
  random = {distribution = "uniform", low = A, high = B, count = N}   (or "normal" with
           mean/sd, "lognormal" with median/sigma), drawn from [sweep] seed
The special key "experiment" varies the experiment file, "theta_prior_error" starts the
estimator from the plant's true theta times (1 + e), (1 - e), ... alternating over theta21..42.
Every combination is one case (zip = true in [sweep]: the lists go together instead). Each case
runs as its own rig instance on its own pair of cores, as many at once as the cores allow.

The sweep folder (default runs/sweeps/<name>/) holds cases.csv (one row per case: its
parameters and figures), failed.txt (cases that failed or diverged: recorded, not fatal),
report.md (the figures' mean and spread per group), plots/<figure>_vs_<parameter>.png and
sweep.json (wall time). Run again and it resumes: cases already done are skipped. The same
sweep file gives the same cases.csv.
"""
import argparse
import concurrent.futures as cf
import csv
import itertools
import json
import math
import os
import random
import shutil
import subprocess
import sys
import threading
import time
import tomllib

sys.path.insert(0, os.path.dirname(__file__))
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

def figure(summary, key):
    v = lookup(summary, key)
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None


def run_case(case, folder, slot, cores, name, figures, diverged_if, keep):
    out = os.path.join(folder, "cases", f"{case['case']:04d}")
    shutil.rmtree(out, ignore_errors=True)
    os.makedirs(out)
    sets = case["sets"] + [f'rig.instance="sweep-{os.getpid()}-{slot}"',
                           f"rig.controller_core={cores[0]}", f"rig.plant_core={cores[1]}"]
    procs = []
    for exe in ("plant_sim", "controller"):
        cmd = [os.path.join(BIN, exe), "--config", case["experiment_file"], "--out", out, "--lockstep"]
        for s in sets:
            cmd += ["--set", s]
        procs.append(subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True))
    errs = [p.communicate()[1] for p in procs]
    codes = [p.returncode for p in procs]
    summary, _ = summarize.summarize_run(out, plant_exit=codes[0], controller_exit=codes[1])
    if STOP.is_set() or any(c < 0 for c in codes) or cut_short(out, summary):
        return None  # stopped by Ctrl-C or a signal: not a result, run again on resume
    figs = {k: figure(summary, k) for k in figures}
    status, why = "ok", ""
    if any(codes):
        status = "failed"
        why = f"plant_sim exited {codes[0]}, controller exited {codes[1]}: " + \
              " ".join(e.strip().splitlines()[-1] for e in errs if e.strip())[:300]
    else:
        bad = [k for k, v in figs.items() if v is None or not math.isfinite(v)]
        over = [k for k, lim in diverged_if.items() if figs.get(k) is not None and abs(figs[k]) > lim]
        if bad or over:
            status = "diverged"
            why = "; ".join([f"{k} is not a finite number" for k in bad] +
                            [f"{k} = {figs[k]:.4g} beyond {diverged_if[k]:.4g}" for k in over])
    if not keep:
        for f in ("plant.csv", "controller.csv"):
            if os.path.exists(os.path.join(out, f)):
                os.unlink(os.path.join(out, f))
    plant_side = summarize.load_json(os.path.join(out, "plant_summary.json")) or {}
    result = {"case": case["case"], "params": case["params"], "sets": case["sets"],
              "status": status, "why": why, "figures": figs,
              "loop_wall_s": plant_side.get("loop_wall_s")}  # case.json only: not deterministic
    with open(os.path.join(out, "case.json"), "w") as f:
        json.dump(result, f, indent=1)
    return result


STOP = threading.Event()  # Ctrl-C: the cases running now are not recorded


def cut_short(out, summary):
    """A run that ended early without an error (its processes were asked to stop)."""
    try:
        with open(os.path.join(out, "config.toml"), "rb") as f:
            exp = tomllib.load(f)["experiment"]
    except (OSError, KeyError, tomllib.TOMLDecodeError):
        return False
    d = summary.get("duration_s")
    return summary.get("complete") and d is not None and d + exp.get("period_s", 1e-3) < exp["duration_s"]


def done_before(folder, case):
    p = os.path.join(folder, "cases", f"{case['case']:04d}", "case.json")
    if not os.path.exists(p):
        return None
    try:
        with open(p) as f:
            r = json.load(f)
    except (OSError, json.JSONDecodeError):
        return None
    # Resumed only if it is the same case (a changed sweep file runs it again).
    return r if r.get("params") == case["params"] and r.get("sets") == case["sets"] else None


class Progress:
    def __init__(self, total, done):
        self.total, self.done, self.failed = total, done, 0
        self.t0 = time.monotonic()
        self.tty = sys.stderr.isatty()
        self.last_line = -1
        self.lock = threading.Lock()

    def step(self, ok):
        with self.lock:
            self.done += 1
            self.failed += 0 if ok else 1
            self.show()

    def show(self):
        frac = self.done / self.total if self.total else 1.0
        bar = "#" * int(30 * frac) + "." * (30 - int(30 * frac))
        el = time.monotonic() - self.t0
        text = f"[{bar}] {self.done}/{self.total} cases, {self.failed} failed/diverged, {el:.0f} s"
        if self.tty:
            sys.stderr.write("\r" + text)
            sys.stderr.flush()
        elif int(frac * 10) != self.last_line:  # a line every tenth in logs
            self.last_line = int(frac * 10)
            print(text, file=sys.stderr)


def slots(jobs):
    cores = sorted(os.sched_getaffinity(0))
    pairs = [(cores[2 * j], cores[2 * j + 1]) for j in range(len(cores) // 2)]
    if not pairs:
        raise SweepError("a lock-step case needs two cores; this process may use "
                         f"{len(cores)}")
    if jobs is None:
        jobs = len(pairs)
    if jobs < 1 or jobs > len(pairs):
        raise SweepError(f"--jobs {jobs}: between 1 and {len(pairs)} here (two cores per case, "
                         f"cores {','.join(map(str, cores))})")
    return pairs[:jobs]


# ---- outputs -------------------------------------------------------------------------------

def fmt(v):
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.9g}"
    if isinstance(v, list):
        return " ".join(fmt(x) for x in v)
    return str(v)


def column(key, kinds):
    """A varied key's column name: factors are times the experiment's own value."""
    return f"{key} (x nominal)" if kinds.get(key) == "factors" else key


def write_cases_csv(folder, keys, kinds, figures, results):
    with open(os.path.join(folder, "cases.csv"), "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["case", "status"] + [column(k, kinds) for k in keys] + figures)
        for r in results:
            w.writerow([r["case"], r["status"]] + [fmt(r["params"][k]) for k in keys] +
                       [fmt(r["figures"].get(k)) for k in figures])
    with open(os.path.join(folder, "failed.txt"), "w") as f:
        for r in results:
            if r["status"] != "ok":
                f.write(f"case {r['case']:04d} {r['status']}: "
                        f"{json.dumps(r['params'])}: {r['why']}\n")


def unit(key):
    """Display scale and unit of a figure, from its name."""
    leaf = key.split(".")[-1]
    if "rel_error" in key or leaf.startswith("theta"):
        return 100.0, "%"
    if leaf.endswith("_m"):
        return 1e3, "mm"
    if leaf.endswith("_ma"):
        return 1.0, "mA"
    if leaf.endswith("_s"):
        return 1.0, "s"
    return 1.0, ""


def label(key):
    s, u = unit(key)
    return f"{key} ({u})" if u else key


def stats(vals):
    n = len(vals)
    mean = sum(vals) / n
    sd = math.sqrt(sum((v - mean) ** 2 for v in vals) / (n - 1)) if n > 1 else 0.0
    return mean, sd, min(vals), max(vals), n


def write_report(folder, sw, keys, kinds, figures, results, path=None):
    group_by = sw.get("group_by", [k for k in keys if k != "experiment.seed"])
    for g in group_by:
        if g not in keys:
            raise SweepError(f"{sw['_path']}: key 'sweep.group_by': '{g}' is not a varied key")
    ok = [r for r in results if r["status"] == "ok"]
    groups = {}
    for r in ok:
        groups.setdefault(tuple(fmt(r["params"][g]) for g in group_by), []).append(r)
    lines = [f"# Sweep `{sw['name']}`", ""]
    if sw.get("description"):
        lines += [sw["description"], ""]
    lines += [f"Sweep file `{os.path.relpath(sw['_path'], ROOT)}`: {len(results)} cases "
             f"({len(ok)} ok, {len(results) - len(ok)} failed or diverged), lock-step."]
    over = [k for k in keys if k not in group_by]
    if over:
        lines.append(f"Mean ± sd (min..max) over {', '.join(over)}, per "
                     f"{', '.join(group_by) if group_by else 'sweep'}.")
    lines.append("")
    if all(len(v) == 1 for v in groups.values()) and not over:
        lines.append("| " + " | ".join([column(g, kinds) for g in group_by] + [label(f) for f in figures]) + " |")
        lines.append("|" + "---|" * (len(group_by) + len(figures)))
        for gk, rs in groups.items():
            cells = []
            for f in figures:
                s, _ = unit(f)
                v = rs[0]["figures"].get(f)
                cells.append("" if v is None else f"{v * s:.4g}")
            lines.append("| " + " | ".join(list(gk) + cells) + " |")
    else:
        for gk, rs in groups.items():
            if group_by:
                lines.append("### " + ", ".join(f"{column(g, kinds)} = {v}" for g, v in zip(group_by, gk)))
                lines.append("")
            lines.append("| figure | mean | sd | min | max | n |")
            lines.append("|---|---|---|---|---|---|")
            for f in figures:
                vals = [r["figures"][f] for r in rs if r["figures"].get(f) is not None]
                if not vals:
                    continue
                s, _ = unit(f)
                m, sd, lo, hi, n = stats([v * s for v in vals])
                lines.append(f"| {label(f)} | {m:.4g} | {sd:.3g} | {lo:.4g} | {hi:.4g} | {n} |")
            lines.append("")
    failed = [r for r in results if r["status"] != "ok"]
    if failed:
        lines += ["", "Failed or diverged:", ""]
        lines += [f"- case {r['case']:04d} {r['status']} {json.dumps(r['params'])}: {r['why']}"
                  for r in failed]
    text = "\n".join(lines).rstrip() + "\n"
    with open(os.path.join(folder, "report.md"), "w") as f:
        f.write(text)
    if path:
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        with open(path, "w") as f:
            f.write(text)


def write_plots(folder, keys, kinds, figures, results):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    pdir = os.path.join(folder, "plots")
    os.makedirs(pdir, exist_ok=True)
    ok = [r for r in results if r["status"] == "ok"]
    for k in keys:
        xs_raw = [r["params"][k] for r in ok]
        numeric = all(isinstance(x, (int, float)) for x in xs_raw)
        cats = sorted({fmt(x) for x in xs_raw}) if not numeric else None
        for f in figures:
            pts = [(x, r["figures"].get(f)) for x, r in zip(xs_raw, ok) if r["figures"].get(f) is not None]
            if not pts:
                continue
            s, _ = unit(f)
            fig, ax = plt.subplots(figsize=(6, 4))
            xs = [x if numeric else cats.index(fmt(x)) for x, _ in pts]
            ax.plot(xs, [v * s for _, v in pts], "o", alpha=0.7)
            if not numeric:
                ax.set_xticks(range(len(cats)), cats, rotation=15)
            ax.set_xlabel(column(k, kinds))
            ax.set_ylabel(label(f))
            ax.grid(True, alpha=0.3)
            fig.tight_layout()
            fig.savefig(os.path.join(pdir, f"{f.replace('.', '_')}_vs_{k.replace('.', '_')}.png"), dpi=90)
            plt.close(fig)


# ---- main ----------------------------------------------------------------------------------

def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("sweep")
    ap.add_argument("--out", help="sweep folder (default runs/sweeps/<name>)")
    ap.add_argument("--jobs", type=int, help="cases at once (default: cores / 2)")
    ap.add_argument("--fresh", action="store_true", help="discard the cases done before")
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument("--report", help="also write report.md here (e.g. report/sweeps/NAME.md)")
    ap.add_argument("--keep-telemetry", action="store_true", help="keep each case's CSV files")
    ap.add_argument("--limit", type=int, help="only the first N cases (a quick look, or timing)")
    a = ap.parse_args()
    try:
        sw = load_sweep(a.sweep)
        figures = sw.get("figures", DEFAULT_FIGURES)
        diverged_if = sw.get("diverged_if", {})
        if not isinstance(figures, list) or not all(isinstance(f, str) for f in figures):
            raise SweepError(f"{a.sweep}: key 'sweep.figures': a list of summary keys")
        keys, kinds, cases = plan_cases(sw)
        if a.limit is not None:
            if a.limit < 1:
                raise SweepError(f"--limit {a.limit}: at least 1")
            cases = cases[:a.limit]
        pairs = slots(a.jobs)
    except SweepError as e:
        print(f"sweep: {e}", file=sys.stderr)
        return 2
    folder = a.out or os.path.join(ROOT, "runs", "sweeps", sw["name"])
    if a.fresh:
        shutil.rmtree(folder, ignore_errors=True)
    os.makedirs(os.path.join(folder, "cases"), exist_ok=True)
    shutil.copyfile(a.sweep, os.path.join(folder, "sweep.toml"))
    results = {}
    pending = []
    for c in cases:
        r = done_before(folder, c)
        if r is not None and r.get("figures", {}).keys() == set(figures):
            results[c["case"]] = r
        else:
            pending.append(c)
    print(f"sweep {sw['name']}: {len(cases)} cases ({len(results)} done before), "
          f"{len(pairs)} at once on cores {pairs}", file=sys.stderr)
    t0 = time.monotonic()
    progress = Progress(len(cases), len(results))
    free = list(range(len(pairs)))
    lock = threading.Lock()

    def work(case):
        with lock:
            slot = free.pop()
        try:
            return run_case(case, folder, slot, pairs[slot], sw["name"], figures, diverged_if,
                            a.keep_telemetry)
        finally:
            with lock:
                free.append(slot)

    interrupted = False
    with cf.ThreadPoolExecutor(max_workers=len(pairs)) as pool:
        futures = [pool.submit(work, c) for c in pending]
        try:
            for fut in cf.as_completed(futures):
                r = fut.result()
                if r is None:
                    continue
                results[r["case"]] = r
                progress.step(r["status"] == "ok")
        except KeyboardInterrupt:
            STOP.set()
            interrupted = True
            for fu in futures:
                fu.cancel()
    if progress.tty:
        sys.stderr.write("\n")
    wall = time.monotonic() - t0
    ordered = [results[c["case"]] for c in cases if c["case"] in results]
    write_cases_csv(folder, keys, kinds, figures, ordered)
    if interrupted:
        print(f"sweep: interrupted; {len(ordered)} of {len(cases)} cases done, run again to resume",
              file=sys.stderr)
        return 130
    try:
        write_report(folder, sw, keys, kinds, figures, ordered, a.report)
    except SweepError as e:
        print(f"sweep: {e}", file=sys.stderr)
        return 2
    if not a.no_plots:
        write_plots(folder, keys, kinds, figures, ordered)
    with open(os.path.join(folder, "sweep.json"), "w") as f:
        json.dump({"name": sw["name"], "cases": len(cases), "run_now": len(pending),
                   "jobs": len(pairs), "wall_s": wall,
                   "failed": sum(r["status"] != "ok" for r in ordered)}, f, indent=1)
    nfail = sum(r["status"] != "ok" for r in ordered)
    print(f"sweep {sw['name']}: {len(pending)} cases run in {wall:.1f} s ({len(cases)} in all, "
          f"{nfail} failed or diverged): {folder}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
