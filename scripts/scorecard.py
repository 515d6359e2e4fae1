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
  frequency      stepped sines of 1 mm from 0.1 Hz until |x1/x_d| < -20 dB: the -3 dB
                 bandwidth and the -90 deg frequency, beside the linearised plant (Eq. 7 at
                 rest) and PID's closed loop on it
Writes DIR (default runs/scorecards/<name>/): scorecard.md, scorecard.json, bode.png,
errors.png; each case's run folder under cases/ (resumed when run again: a case already done
with the same settings is not run again). The same law gives the same scorecard.md.
"""
import argparse
import json
import math
import os
import shutil
import sys
import time
import tomllib

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from sweep_plan import ROOT, SweepError, nominal, toml_value  # noqa: E402
from sweep_run import run_cases, slots  # noqa: E402
from scorecard_figures import (STEP, SETTLE_BAND, figures_of, frequency_response,  # noqa: E402
                               linear_responses)

BASELINES = ["backstepping_table5", "pid"]  # Table 5 and Table 3
FREQUENCIES_HZ = [0.1, 0.2, 0.5, 1, 2, 3, 5, 7, 10, 15, 20, 30, 50, 70, 100, 150]
FR_AMPLITUDE_M = 0.001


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
        dur = round(max(3.0, 1.0 + 6.0 / f), 3)
        ref = {"kind": "sine", "amplitude": FR_AMPLITUDE_M, "frequency_hz": float(f)}
        add(f"{f:g} Hz", "frequency", case_experiment(base_file, folder, f"freq{f:g}", ref, dur),
            meta={"frequency_hz": float(f)})
    return cases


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
    results, pending = {}, []
    for c in cases:
        p = os.path.join(folder, "cases", f"{c['case']:04d}", "scorecard.json")
        try:
            with open(p) as f:
                r = json.load(f)
            if r.get("params") == c["params"] and r.get("sets") == c["sets"] and \
                    r.get("experiment") == open(c["experiment_file"]).read():
                results[c["case"]] = r
                continue
        except (OSError, json.JSONDecodeError):
            pass
        pending.append(c)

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

    if run_cases(pending, folder, pairs, name, [], {}, True, record):
        raise KeyboardInterrupt
    ordered = [results[c["case"]] for c in cases]
    points = [(r["params"]["frequency_hz"], r["figures"]) for r in ordered
              if r["params"]["kind"] == "frequency" and r["figures"]]
    fr, bw, f90 = frequency_response(points)
    return {"name": name, "experiment": os.path.relpath(exp, ROOT), "sets": sets,
            "cases": [r for r in ordered if r["params"]["kind"] != "frequency"],
            "frequency_response": fr, "bandwidth_hz": bw, "minus_90_deg_hz": f90,
            "linear": linear_responses(exp, sets, [p[0] for p in fr]) if fr else None}


# ---- the outputs ---------------------------------------------------------------------------

def fmt(v, digits=4):
    if v is None:
        return "-"
    if isinstance(v, float) and not math.isfinite(v):
        return str(v)
    return f"{v:.{digits}g}"


def minus_90(card):
    if card["minus_90_deg_hz"] is not None:
        return f"at {fmt(card['minus_90_deg_hz'], 3)} Hz"
    fr = card["frequency_response"]
    return f"not reached by {fr[-1][0]:g} Hz" if fr else "not measured"


def write_md(folder, card, baselines):
    L = [f"# Scorecard: {card['name']}", "",
         f"Lock-step, the experiment `{card['experiment']}`" +
         (f" with `{' '.join(card['sets'])}`" if card["sets"] else "") +
         f"; each case as `scripts/scorecard.py` documents it. Steady figures from the "
         f"experiment's steady window; chatter: the RMS of the valve current above ten times the "
         f"reference's band (at least 10 Hz); settling: to {SETTLE_BAND * 100:g} % of the step.", "",
         "| case | steady RMS e (mm) | steady max e (mm) | peak u (mA) | steady RMS u (mA) | chatter (mA) | saturated | settling (s) |",
         "|---|---|---|---|---|---|---|---|"]
    for r in card["cases"]:
        f = r["figures"]
        if f is None:
            L.append(f"| {r['params']['name']} | {r['status']}: {r['why'][:80]} | | | | | | |")
            continue
        L.append(f"| {r['params']['name']} | {fmt(f['steady_rms_error_mm'])} | {fmt(f['steady_max_abs_error_mm'])} | "
                 f"{fmt(f['peak_abs_u_ma'])} | {fmt(f['steady_rms_u_ma'])} | {fmt(f['chatter_ma'])} | "
                 f"{f['saturated_fraction'] * 100:.1f} % | {fmt(f['settling_s'])} |")
    L += ["", f"**Frequency response** (x1/x_d, stepped sines of {FR_AMPLITUDE_M * 1e3:g} mm): "
          f"-3 dB bandwidth {fmt(card['bandwidth_hz'], 3)} Hz, -90 deg {minus_90(card)} "
          "(`bode.png`).", "", "| f (Hz) | magnitude (dB) | phase (deg) | linearised plant x1/u, normalised (dB) |",
          "|---|---|---|---|"]
    lin = card["linear"]["plant"] if card["linear"] else None
    for i, (f, m, p) in enumerate(card["frequency_response"]):
        L.append(f"| {f:g} | {m:.2f} | {p:.1f} | {20 * math.log10(abs(lin[i])):.2f} |" if lin is not None
                 else f"| {f:g} | {m:.2f} | {p:.1f} | |")
    if baselines:
        names = [card["name"]] + [b["name"] for b in baselines]
        L += ["", "## Beside backstepping (Table 5) and PID (Table 3)", "",
              "Steady RMS error (mm), per case:", "",
              "| case | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
        for i, r in enumerate(card["cases"]):
            row = [r] + [b["cases"][i] for b in baselines]
            L.append(f"| {r['params']['name']} | " + " | ".join(
                fmt(x["figures"]["steady_rms_error_mm"]) if x["figures"] else x["status"] for x in row) + " |")
        L.append("| -3 dB bandwidth (Hz) | " + " | ".join(fmt(c["bandwidth_hz"], 3) for c in [card] + baselines) + " |")
        L.append("| chatter, the experiment's reference (mA) | " + " | ".join(
            fmt(c["cases"][0]["figures"]["chatter_ma"]) if c["cases"][0]["figures"] else "-"
            for c in [card] + baselines) + " |")
    with open(os.path.join(folder, "scorecard.md"), "w") as f:
        f.write("\n".join(L) + "\n")


def write_plots(folder, card, baselines):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (am, ap) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    for c, style in zip([card] + baselines, ["-o", "--s", ":^"]):
        fr = np.array(c["frequency_response"])
        if fr.size:
            am.semilogx(fr[:, 0], fr[:, 1], style, label=c["name"])
            ap.semilogx(fr[:, 0], fr[:, 2], style, label=c["name"])
    if card["linear"]:
        f = np.array([p[0] for p in card["frequency_response"]])
        for key, label in (("plant", "linearised plant x1/u (normalised)"),
                           ("pid_closed_loop", "PID on the linearised plant")):
            h = np.asarray(card["linear"][key])
            am.semilogx(f, 20 * np.log10(np.abs(h)), "k-" if key == "plant" else "k--", lw=0.8, label=label)
            ap.semilogx(f, np.degrees(np.unwrap(np.angle(h))), "k-" if key == "plant" else "k--", lw=0.8)
    am.axhline(-3, color="grey", lw=0.5)
    ap.axhline(-90, color="grey", lw=0.5)
    am.set_ylabel("|x1/x_d| (dB)")
    ap.set_ylabel("phase (deg)")
    ap.set_xlabel("frequency (Hz)")
    am.legend(fontsize=8)
    am.set_title(f"Closed-loop frequency response, lock-step ({card['name']})")
    fig.tight_layout()
    fig.savefig(os.path.join(folder, "bode.png"), dpi=110, metadata={"Software": None})
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(9, 4.5))
    names = [r["params"]["name"] for r in card["cases"]]
    x = np.arange(len(names))
    cards = [card] + baselines
    for j, c in enumerate(cards):
        v = [r["figures"]["steady_rms_error_mm"] if r["figures"] else np.nan for r in c["cases"]]
        ax.bar(x + (j - (len(cards) - 1) / 2) * 0.8 / len(cards), v, 0.8 / len(cards), label=c["name"])
    ax.set_yscale("log")
    ax.set_xticks(x, names, rotation=35, ha="right", fontsize=8)
    ax.set_ylabel("steady RMS error (mm)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(folder, "errors.png"), dpi=110, metadata={"Software": None})
    plt.close(fig)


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
    write_md(folder, card, baselines)
    with open(os.path.join(folder, "scorecard.json"), "w") as f:
        lin = card["linear"] or {}
        json.dump({**{k: v for k, v in card.items() if k != "linear"},
                   "linear_db": {k: [20 * math.log10(abs(h)) for h in v] for k, v in lin.items()}},
                  f, indent=1)
    if not a.no_plots:
        write_plots(folder, card, baselines)
    print(f"scorecard {card['name']}: bandwidth {fmt(card['bandwidth_hz'], 3)} Hz, "
          f"{time.monotonic() - t0:.1f} s: {os.path.join(folder, 'scorecard.md')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
