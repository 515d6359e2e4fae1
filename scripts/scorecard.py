#!/usr/bin/python3
"""A control law's scorecard, in lock-step on the sweep engine: the same cases for every law,
beside backstepping (Table 5) and PID (Table 3).

usage: scorecard.py EXPERIMENT_OR_LAW [--set KEY=VALUE ...] [--out DIR] [--fresh]
                    [--no-baselines] [--no-plots]

EXPERIMENT_OR_LAW: an experiment under config/experiments/ (or a .toml path), or the name of a
law, which then runs on backstepping_table5's experiment with controller.law set to it (--set
controller.law_library=... for a law outside the rig's laws folder). The cases:
  references     the experiment's own (the paper's sine), a three-tone multi-sine, a smooth
                 trapezoid, a rate-limited step (its settling time)
  load step      +2000 N on the load force at 10 s
  plant          mass x1.5 and x0.5, bulk modulus x0.6, supply pressure x0.7, valve time
                 constant x2 (the law keeps what it was tuned for: controller.* unchanged)
  wire           ADC noise x4; one extra period of delay on the sensors' way
  frequency      stepped sines of 1 mm from 0.1 Hz until |x1/x_d| < -20 dB, each run again
                 smaller (down to 0.05 mm) until its peak command stays below 80 % of the
                 limit: the -3 dB bandwidth and the -90 deg frequency over the points in that
                 linear range, each point's harmonic distortion, the frequency from which the
                 1 mm sine saturates (its own figure), beside the linearised plant (Eq. 7 at
                 rest) and PID's closed loop on it
Writes DIR (default runs/scorecards/<name>/): scorecard.md, scorecard.json, bode.png,
errors.png; each case's run folder under cases/ (resumed when run again: a case already done
with the same settings is not run again). The same law gives the same scorecard.md. A case
that fails (a refused start, a law that faulted) is named with its reason in scorecard.md and
on the terminal, and the exit status is then 1.
"""
import argparse
import json
import math
import os
import shutil
import sys
import time
import tomllib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from sweep_plan import ROOT, SweepError, nominal, toml_value  # noqa: E402
from sweep_run import run_cases, slots  # noqa: E402
from scorecard_figures import (STEP, figures_of, frequency_response,  # noqa: E402
                               linear_responses)
from scorecard_report import (FR_AMPLITUDE_M, LINEAR_FRACTION, MIN_AMPLITUDE_M,  # noqa: E402
                              bandwidth, fmt, write_md, write_plots)

BASELINES = ["backstepping_table5", "pid"]  # Table 5 and Table 3
FREQUENCIES_HZ = [0.1, 0.2, 0.5, 1, 2, 3, 5, 7, 10, 15, 20, 30, 50, 70, 100, 150]
AMPLITUDE_ROUNDS = 6  # runs a frequency, at most, in the search for the linear range


# ---- the cases -----------------------------------------------------------------------------

def reference_cases():
    return [
        ("sine (the experiment's)", None),
        ("multi-sine, 3 tones", {"kind": "multisine",
                                 "tones": [[0.02, 0.2, 0.0], [0.015, 0.7, 1.0], [0.01, 1.5, 2.0]]}),
        ("trapezoid", {"kind": "trapezoid", "amplitude": 0.05, "ramp_s": 0.5, "hold_s": 1.0,
                       "period_s": 4.0}),
        ("rate-limited step", {"kind": "step", **STEP}),
    ]


def plant_cases(exp):
    def factor(key, f):
        return f"{key}={toml_value(nominal({'_path': exp}, exp, key) * f)}"
    return [
        ("load step +2000 N at 10 s", ["load.step_n=2000.0", "load.step_time_s=10.0"]),
        ("mass x1.5", [factor("plant.load_mass_kg", 1.5)]),
        ("mass x0.5", [factor("plant.load_mass_kg", 0.5)]),
        ("bulk modulus x0.6", [factor("plant.bulk_modulus_pa", 0.6)]),
        ("supply pressure x0.7", [factor("plant.supply_pressure_pa", 0.7)]),
        ("valve time constant x2", [factor("plant.valve_time_constant_s", 2.0)]),
        ("ADC noise x4", [factor("wire.noise_lsb", 4.0)]),
        ("one extra period of delay", [
            f"wire.sensor_delay_us={toml_value(nominal({'_path': exp}, exp, 'experiment.period_s') * 1e6)}"]),
    ]


def dump_toml(doc):
    """A TOML text of doc (tables, arrays of tables, scalars, lists), for a case's experiment."""
    lines = []

    def table(d, path):
        simple = {k: v for k, v in d.items() if not isinstance(v, dict) and not is_tables(v)}
        if path and (simple or not d):
            lines.append(f"[{path}]")
        for k, v in simple.items():
            lines.append(f"{k} = {toml_value(v)}")
        for k, v in d.items():
            sub = f"{path}.{k}" if path else k
            if isinstance(v, dict):
                table(v, sub)
            elif is_tables(v):
                for t in v:
                    lines.append(f"[[{sub}]]")
                    lines.extend(f"{kk} = {toml_value(vv)}" for kk, vv in t.items())

    def is_tables(v):
        return isinstance(v, list) and v and all(isinstance(x, dict) for x in v)

    table(doc, "")
    return "\n".join(lines) + "\n"


def case_experiment(base_file, folder, tag, reference=None, duration_s=None):
    """The experiment file of a case: the base with its reference replaced (a --set cannot take
    the sine's keys away), its plant file made absolute."""
    with open(base_file, "rb") as f:
        doc = tomllib.load(f)
    pf = doc["experiment"].get("plant_file")
    if pf and not os.path.isabs(pf):
        doc["experiment"]["plant_file"] = os.path.normpath(os.path.join(os.path.dirname(base_file), pf))
    if reference is not None:
        doc.setdefault("controller", {})["reference"] = dict(reference)
    if duration_s is not None:
        doc["experiment"]["duration_s"] = float(duration_s)
    doc["experiment"]["mode"] = "lockstep"
    path = os.path.join(folder, "experiments", tag + ".toml")
    os.makedirs(os.path.dirname(path), exist_ok=True)
    text = dump_toml(doc)
    if not os.path.exists(path) or open(path).read() != text:
        with open(path, "w") as f:
            f.write(text)
    return path


def plan(base_file, sets, folder):
    cases = []
    with open(base_file, "rb") as f:
        own_reference = tomllib.load(f).get("controller", {}).get("reference")

    def add(name, kind, exp, extra=(), meta=None):
        cases.append({"case": len(cases), "params": {"name": name, "kind": kind, **(meta or {})},
                      "experiment_file": exp, "sets": list(sets) + list(extra)})
    for i, (name, ref) in enumerate(reference_cases()):
        add(name, "reference", case_experiment(base_file, folder, f"reference{i}", ref),
            meta={"reference": ref if ref is not None else own_reference})
    own = case_experiment(base_file, folder, "reference0")
    for name, extra in plant_cases(base_file):
        add(name, "deviation", own, extra)
    for f in FREQUENCIES_HZ:
        cases.append(frequency_case(len(cases), base_file, sets, folder, f, FR_AMPLITUDE_M))
    return cases


def frequency_case(index, base_file, sets, folder, f, amplitude_m):
    """A stepped sine of amplitude_m at f (its tag names both, so that a smaller one of a later
    round is a case of its own)."""
    dur = round(max(3.0, 1.0 + 6.0 / f), 3)
    ref = {"kind": "sine", "amplitude": amplitude_m, "frequency_hz": float(f)}
    tag = f"freq{f:g}" if amplitude_m == FR_AMPLITUDE_M else f"freq{f:g}_a{amplitude_m * 1e6:g}um"
    return {"case": index, "params": {"name": f"{f:g} Hz, {amplitude_m * 1e3:g} mm", "kind": "frequency",
                                      "frequency_hz": float(f), "amplitude_m": amplitude_m},
            "experiment_file": case_experiment(base_file, folder, tag, ref, dur), "sets": list(sets)}


def smaller_amplitude(amplitude_m, peak_u_ma, u_limit_ma):
    """The next amplitude of a point whose command went above LINEAR_FRACTION of the limit:
    scaled to 90 % of that fraction as a linear loop's command scales (three significant
    digits, so that a case's name is stable), not below MIN_AMPLITUDE_M; None at the floor."""
    if amplitude_m <= MIN_AMPLITUDE_M:
        return None
    factor = 0.9 * LINEAR_FRACTION * u_limit_ma / max(peak_u_ma, 1e-12)
    if peak_u_ma >= 0.999 * u_limit_ma:
        factor = min(factor, 0.25)  # clipped at the limit: the ratio says too little
    a = float(f"{amplitude_m * factor:.3g}")
    return max(a, MIN_AMPLITUDE_M)


# ---- one law -------------------------------------------------------------------------------

def resolve(arg, sets):
    """The experiment file and the --set list for a scorecard argument."""
    if arg.endswith(".toml"):
        if not os.path.isfile(arg):
            raise SweepError(f"{arg}: no such experiment file")
        return os.path.abspath(arg), list(sets), os.path.splitext(os.path.basename(arg))[0]
    exp = os.path.join(ROOT, "config", "experiments", arg + ".toml")
    if os.path.isfile(exp):
        return exp, list(sets), arg
    # A law's name: on backstepping_table5's experiment (its model, its reference).
    return (os.path.join(ROOT, "config", "experiments", "backstepping_table5.toml"),
            [f'controller.law="{arg}"'] + list(sets), arg)


def score(arg, sets, folder, pairs, fresh):
    exp, sets, name = resolve(arg, sets)
    if fresh:
        shutil.rmtree(folder, ignore_errors=True)
    os.makedirs(os.path.join(folder, "cases"), exist_ok=True)
    cases = plan(exp, sets, folder)
    with open(exp, "rb") as f:
        doc = tomllib.load(f)
    steady_from = doc["experiment"].get("steady_from_s", 4.0)
    u_limit = doc.get("controller", {}).get("u_limit_ma", 10.0)
    results = {}

    def record(r):
        c = cases[r["case"]]
        out = os.path.join(folder, "cases", f"{c['case']:04d}")
        figs = figures_of(out, c, u_limit, steady_from) if r["status"] == "ok" else None
        for f in ("plant.csv", "controller.csv"):
            if os.path.exists(os.path.join(out, f)):
                os.unlink(os.path.join(out, f))
        res = {"case": c["case"], "params": c["params"], "sets": c["sets"], "status": r["status"],
               "why": r["why"], "figures": figs, "experiment": open(c["experiment_file"]).read()}
        with open(os.path.join(out, "scorecard.json"), "w") as f:
            json.dump(res, f, indent=1)
        results[c["case"]] = res
        print(f"  {name}: {c['params']['name']}: {r['status']}", file=sys.stderr)

    def run(batch):
        pending = [c for c in batch if not done_before(folder, c, results)]
        if run_cases(pending, folder, pairs, [], {}, True, record):
            raise KeyboardInterrupt

    run(cases)
    # The frequency points in the linear range: a point whose command went above the fraction
    # of its limit is run again smaller, round by round.
    latest = {c["params"]["frequency_hz"]: c for c in cases if c["params"]["kind"] == "frequency"}
    for _ in range(AMPLITUDE_ROUNDS - 1):
        batch = []
        for f, c in latest.items():
            figs = results[c["case"]]["figures"]
            if figs is None or figs["peak_u_fraction"] <= LINEAR_FRACTION:
                continue
            a = smaller_amplitude(c["params"]["amplitude_m"], figs["peak_u_ma"], u_limit)
            if a is not None:
                batch.append(frequency_case(len(cases) + len(batch), exp, sets, folder, f, a))
        if not batch:
            break
        cases += batch
        run(batch)
        latest.update({c["params"]["frequency_hz"]: c for c in batch})
    ordered = [results[c["case"]] for c in cases]
    points = [(f, results[c["case"]]["figures"], c["params"]["amplitude_m"],
               results[c["case"]]["figures"]["peak_u_fraction"] <= LINEAR_FRACTION)
              for f, c in sorted(latest.items()) if results[c["case"]]["figures"]]
    fr, bw, f90 = frequency_response(points)
    # Where the test sine itself drives the valve beyond the linear range: the lowest
    # frequency whose first (full-amplitude) run had to be made smaller.
    first = [r for r in ordered if r["params"]["kind"] == "frequency" and r["figures"] and
             r["params"]["amplitude_m"] == FR_AMPLITUDE_M]
    sat = [r["params"]["frequency_hz"] for r in first if r["figures"]["peak_u_fraction"] > LINEAR_FRACTION]
    return {"name": name, "experiment": os.path.relpath(exp, ROOT), "experiment_file": exp, "sets": sets,
            "cases": [r for r in ordered if r["params"]["kind"] != "frequency"],
            "failed": [{"case": r["params"]["name"], "status": r["status"], "why": r["why"]}
                       for r in ordered if r["status"] != "ok"],
            "frequency_response": fr, "bandwidth_hz": bw, "minus_90_deg_hz": f90,
            "saturation_limited_hz": min(sat) if sat else None,
            "linear": linear_responses(exp, sets, [p["frequency_hz"] for p in fr]) if fr else None}


def done_before(folder, c, results):
    """A case already run with the same settings (its scorecard.json): taken into results."""
    p = os.path.join(folder, "cases", f"{c['case']:04d}", "scorecard.json")
    try:
        with open(p) as f:
            r = json.load(f)
        with open(c["experiment_file"]) as f:
            same = r.get("params") == c["params"] and r.get("sets") == c["sets"] and \
                r.get("experiment") == f.read()
    except (OSError, json.JSONDecodeError):
        return False
    if same:
        results[c["case"]] = r
    return same


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("law", metavar="EXPERIMENT_OR_LAW")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--out", help="the scorecard's folder (default runs/scorecards/<name>)")
    ap.add_argument("--fresh", action="store_true", help="run every case again")
    ap.add_argument("--no-baselines", action="store_true", help="without backstepping and PID beside it")
    ap.add_argument("--no-plots", action="store_true")
    a = ap.parse_args()
    t0 = time.monotonic()
    try:
        pairs = slots(None)[:1]
        root = os.path.join(ROOT, "runs", "scorecards")
        name = resolve(a.law, a.set)[2]
        folder = a.out or os.path.join(root, name)
        card = score(a.law, a.set, folder, pairs, a.fresh)
        baselines = [] if a.no_baselines else [
            score(b, [], os.path.join(os.path.dirname(os.path.abspath(folder)), "baselines", b), pairs, False)
            for b in BASELINES if b != name]
    except SweepError as e:
        print(f"scorecard: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("scorecard: interrupted; run again to resume", file=sys.stderr)
        return 130
    with open(card["experiment_file"], "rb") as f:
        u_limit = tomllib.load(f).get("controller", {}).get("u_limit_ma", 10.0)
    write_md(folder, card, baselines, u_limit)
    with open(os.path.join(folder, "scorecard.json"), "w") as f:
        lin = card["linear"] or {}
        json.dump({**{k: v for k, v in card.items() if k not in ("linear", "experiment_file")},
                   "linear_db": {k: [20 * math.log10(abs(h)) for h in v] for k, v in lin.items()}},
                  f, indent=1)
    if not a.no_plots:
        write_plots(folder, card, baselines)
    sat = card["saturation_limited_hz"]
    print(f"scorecard {card['name']}: bandwidth {bandwidth(card)} (linear range), "
          f"saturation-limited {'from ' + fmt(sat, 3) + ' Hz' if sat is not None else 'nowhere'}, "
          f"{time.monotonic() - t0:.1f} s: {os.path.join(folder, 'scorecard.md')}")
    # A scorecard with a failed case is not a scorecard: each named, and a non-zero exit.
    failed = [(c["name"], x) for c in [card] + baselines for x in c["failed"]]
    for law, x in failed:
        print(f"scorecard: {law}: case '{x['case']}' {x['status']}: {x['why']}", file=sys.stderr)
    if failed:
        print(f"scorecard: {len(failed)} case(s) failed (listed in {os.path.join(folder, 'scorecard.md')})",
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
