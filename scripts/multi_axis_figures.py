#!/usr/bin/python3
"""The multi-axis figures, beside the single-axis ones: the beam and the Stewart platform in
lock-step on the paper's kind of reference (a 0.5 Hz sine: 0.05 m of heave, 0.05 rad of pitch
or roll, both together), each law (decentralised: the paper's backstepping per leg; coupled:
the body's model through the Jacobian), with the payload centred and off the centre. Prints
each actuator's steady RMS length error (the worst leg's), the pose error RMS per degree of
freedom, and single-axis backstepping (backstepping_table5) on the same kind of reference.

  scripts/multi_axis_figures.py [--out DIR (runs/multi_axis_figures)] [--rig beam|stewart] [--json FILE]
"""
import argparse
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# The off-centre payload: its centre of mass moved in the body frame (m), known to the coupled
# law (its body model), not to the decentralised one.
OFF_CENTRE = {"beam": [0.3, 0.0, 0.0], "stewart": [0.2, 0.1, 0.0]}
MOTIONS = {"beam": {"heave": {"d_z": 1.0}, "pitch": {"d_z": 0.0, "d_pitch": 1.0},
                    "heave+pitch": {"d_z": 1.0, "d_pitch": 1.0}},
           "stewart": {"heave": {"d_z": 1.0}, "roll": {"d_z": 0.0, "d_roll": 1.0},
                       "heave+roll": {"d_z": 1.0, "d_roll": 1.0}}}


def run(experiment, out, sets):
    cmd = [os.path.join(ROOT, "scripts", "run_hil.sh"), experiment, "--lockstep", "--no-build",
           "--no-plots", "--out", out]
    for s in sets:
        cmd += ["--set", s]
    r = subprocess.run(cmd, capture_output=True, text=True)
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    if r.returncode != 0:
        print(f"multi_axis_figures: {experiment} {sets}: exit {r.returncode}", file=sys.stderr)
    return summary


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=os.path.join(ROOT, "runs", "multi_axis_figures"))
    ap.add_argument("--rig", choices=["beam", "stewart"], action="append")
    ap.add_argument("--json")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    rows = []
    single = run("backstepping_table5", os.path.join(a.out, "single_axis"), [])
    single_mm = single["tracking"]["steady_rms_error_m"] * 1e3
    print(f"single-axis backstepping (backstepping_table5, 0.05 m, 0.5 Hz): "
          f"{single_mm:.4f} mm steady RMS")
    print("| rig | motion | payload | law | worst leg, mm RMS | legs, mm RMS | pose RMS per DOF |")
    print("|---|---|---|---|---|---|---|")
    for rig in a.rig or ["beam", "stewart"]:
        for motion, direction in MOTIONS[rig].items():
            for payload in ("centred", "off centre"):
                for kind in ("backstepping", "coupled"):
                    law = f"{rig}_{kind}"
                    sets = [f"controller.law={law}"]
                    sets += [f"controller.{law}.{k}={v}" for k, v in direction.items()]
                    if payload == "off centre":
                        c = OFF_CENTRE[rig]
                        sets.append(f"plant.body.centre_of_mass_m=[{c[0]}, {c[1]}, {c[2]}]")
                        if kind == "coupled":
                            sets += [f"controller.{law}.centre_{x}_m={v}"
                                     for x, v in zip("xyz", c)]
                    name = f"{rig}_{motion}_{payload.replace(' ', '_')}_{kind}".replace("+", "_")
                    s = run(rig, os.path.join(a.out, name), sets)
                    ax = s.get("axes") or {}
                    legs = {k: v["steady_rms_error_m"] * 1e3 for k, v in ax.get("legs", {}).items()}
                    pose = {k: v["steady_rms_error"] for k, v in ax.get("pose", {}).items()}
                    worst = max(legs.values()) if legs else float("nan")
                    rows.append({"rig": rig, "motion": motion, "payload": payload, "law": law,
                                 "worst_leg_mm": worst, "legs_mm": legs, "pose": pose,
                                 "complete": s.get("complete"), "ending": s.get("ending")})
                    leg_text = " ".join(f"{v:.4f}" for v in legs.values())
                    pose_text = ", ".join(
                        f"{k} {v * 1e3:.4f} {'mm' if k in ('x', 'y', 'z') else 'mrad'}"
                        for k, v in pose.items())
                    print(f"| {rig} | {motion} | {payload} | {kind} | {worst:.4f} | {leg_text} | "
                          f"{pose_text} |", flush=True)
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"single_axis_mm": single_mm, "cases": rows}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
