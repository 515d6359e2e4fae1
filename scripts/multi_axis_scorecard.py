#!/usr/bin/python3
"""A multi-axis law's scorecard, in lock-step: the single-axis scorecard's battery
(scorecard.py) on a multi-axis rig, per actuator where it is a plant's, and the coupling case.

usage: multi_axis_scorecard.py EXPERIMENT LAW [--set KEY=VALUE ...] [--out DIR]

EXPERIMENT: beam or stewart (config/experiments/), or a .toml path; LAW: its law (beam_coupled,
stewart_backstepping, a library's with --set controller.law_library=...). The cases:
  references   the experiment's own (the paper's sine), a three-tone multi-sine, a smooth
               trapezoid, a rate-limited step, each along the law's pose direction (d_z .. d_yaw)
  per actuator bulk modulus x0.6, supply pressure x0.7, valve time constant x2, each on one leg
               alone (plant.legs.<leg>.*: the others as they were; the law keeps its model)
  wire         ADC noise x4; one extra period of delay on the sensors' way
  coupling     the payload's centre of mass off the centre (the beam's 0.3 m along x, the
               platform's (0.2, 0.1, 0) m), the law not told
Each case's figures: the worst leg's steady RMS and largest length error, the pose's worst
degree of freedom's steady RMS, the largest valve current of any leg. Writes DIR (default
runs/scorecards/<law>/): scorecard.md, scorecard.json and each case's run folder; prints the
table. A case that fails (a refused start, a law that faulted) is named with its reason, and
the exit status is then 1.
"""
import argparse
import json
import os
import subprocess
import sys
import tomllib

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from axes_figures import legs_of  # noqa: E402
from run_figures import load_csv  # noqa: E402
from scorecard import case_experiment, reference_cases  # noqa: E402
from sweep_plan import ROOT, SweepError, nominal, toml_value  # noqa: E402

OFF_CENTRE = {"beam": [0.3, 0.0, 0.0], "stewart": [0.2, 0.1, 0.0]}
PER_LEG = [("bulk modulus x0.6", "bulk_modulus_pa", 0.6),
           ("supply pressure x0.7", "supply_pressure_pa", 0.7),
           ("valve time constant x2", "valve_time_constant_s", 2.0)]


def leg_nominal(exp, key):
    """A cylinder key's value on the rig: the experiment's or its plant file's, else Table 1's
    (every leg's cylinder is Table 1's unless the files say otherwise)."""
    try:
        return nominal({"_path": exp}, exp, key)
    except SweepError:
        table1 = os.path.join(ROOT, "config", "plant", "table1.toml")
        return nominal({"_path": exp}, table1, key)


def plan(exp, law, sets, folder):
    with open(exp, "rb") as f:
        doc = tomllib.load(f)
    kind = "beam" if "beam" in os.path.basename(exp) or law.startswith("beam") else "stewart"
    legs = legs_of(doc)
    base = list(sets) + [f"controller.law={law}"]
    cases = []

    def add(name, group, experiment, extra=()):
        cases.append({"name": name, "group": group, "experiment": experiment,
                      "sets": base + list(extra)})
    for i, (name, ref) in enumerate(reference_cases()):
        add(name, "reference", case_experiment(exp, folder, f"reference{i}", ref))
    own = case_experiment(exp, folder, "reference0")
    for name, key, factor in PER_LEG:
        value = leg_nominal(exp, f"plant.{key}")
        for leg in legs:
            add(f"{name}, leg {leg}", "per actuator", own,
                [f"plant.legs.{leg}.{key}={toml_value(value * factor)}"])
    add("ADC noise x4", "wire", own,
        [f"wire.noise_lsb={toml_value(nominal({'_path': exp}, exp, 'wire.noise_lsb') * 4.0)}"])
    period = nominal({"_path": exp}, exp, "experiment.period_s")
    add("one extra period of delay", "wire", own, [f"wire.sensor_delay_us={toml_value(period * 1e6)}"])
    c = OFF_CENTRE[kind]
    add("payload off the centre", "coupling", own,
        [f"plant.body.centre_of_mass_m=[{c[0]}, {c[1]}, {c[2]}]"])
    return cases, legs


def figures(out, legs):
    s = json.load(open(os.path.join(out, "summary.json")))
    axes = s.get("axes") or {}
    if not s.get("complete") or s.get("ending") or not axes.get("legs"):
        reason = s.get("ending") or (s.get("crash") or {}) or "incomplete"
        return None, str(reason)
    ctrl = load_csv(os.path.join(out, "controller.csv"))
    peak = max(float(np.nanmax(np.abs(ctrl[f"command_valve_current_{leg}"]))) for leg in legs)
    pose = axes.get("pose", {})
    worst_pose = max(pose, key=lambda k: pose[k]["steady_rms_error"]) if pose else None
    return {"worst_leg": axes["worst_leg"],
            "worst_leg_rms_mm": axes["worst_leg_steady_rms_error_m"] * 1e3,
            "worst_leg_max_mm": max(v["steady_max_abs_error_m"] for v in axes["legs"].values()) * 1e3,
            "worst_pose_dof": worst_pose,
            "worst_pose_rms": pose[worst_pose]["steady_rms_error"] if worst_pose else None,
            "peak_valve_ma": peak}, None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("experiment")
    ap.add_argument("law")
    ap.add_argument("--set", action="append", default=[], dest="sets")
    ap.add_argument("--out")
    a = ap.parse_args()
    exp = a.experiment if a.experiment.endswith(".toml") else \
        os.path.join(ROOT, "config", "experiments", a.experiment + ".toml")
    folder = a.out or os.path.join(ROOT, "runs", "scorecards", a.law)
    os.makedirs(folder, exist_ok=True)
    cases, legs = plan(exp, a.law, a.sets, folder)
    rows, failed = [], 0
    lines = [f"# Scorecard: {a.law} on {os.path.basename(exp)} (lock-step)", "",
             "| case | group | worst leg | its steady RMS, mm | largest error, mm | "
             "worst pose DOF, steady RMS | peak valve current, mA |",
             "|---|---|---|---|---|---|---|"]
    print("\n".join(lines[2:]))
    for i, c in enumerate(cases):
        out = os.path.join(folder, "cases", f"{i:02d}")
        cmd = [os.path.join(ROOT, "scripts", "run_hil.sh"), c["experiment"], "--lockstep",
               "--no-build", "--no-plots", "--out", out]
        for s in c["sets"]:
            cmd += ["--set", s]
        subprocess.run(cmd, capture_output=True, text=True)
        f, why = figures(out, legs) if os.path.exists(os.path.join(out, "summary.json")) \
            else (None, "no summary (the run did not start)")
        rows.append({**c, "figures": f, "failure": why})
        if f is None:
            failed += 1
            line = f"| {c['name']} | {c['group']} | failed: {why} | | | | |"
        else:
            unit = "mm" if f["worst_pose_dof"] in ("x", "y", "z") else "mrad"
            line = (f"| {c['name']} | {c['group']} | {f['worst_leg']} | {f['worst_leg_rms_mm']:.4f} | "
                    f"{f['worst_leg_max_mm']:.4f} | {f['worst_pose_dof']} "
                    f"{f['worst_pose_rms'] * 1e3:.4f} {unit} | {f['peak_valve_ma']:.2f} |")
        lines.append(line)
        print(line, flush=True)
    with open(os.path.join(folder, "scorecard.md"), "w") as fh:
        fh.write("\n".join(lines) + "\n")
    with open(os.path.join(folder, "scorecard.json"), "w") as fh:
        json.dump({"law": a.law, "experiment": exp, "cases": rows}, fh, indent=1)
    print(f"scorecard: {folder}/scorecard.md ({len(cases)} cases, {failed} failed)")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
