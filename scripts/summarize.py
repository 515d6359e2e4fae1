#!/usr/bin/python3
"""Merges a run folder's plant and controller outputs into summary.json, events.log, config.toml.

The tracking error is e = x_d - x1 with x1 the plant's TRUE position (plant.csv), x_d the
controller's reference (controller.csv), joined sample by sample in lock-step and by the
CLOCK_MONOTONIC stamps (interpolating the plant) in real time.

usage: summarize.py RUN_DIR [--steady-from S]
"""
import argparse
import json
import os
import shutil
import sys

import numpy as np

THETA = ["theta21", "theta22", "theta23", "theta24", "theta31", "theta32", "theta33",
         "theta41", "theta42"]


def load_csv(path):
    data = np.genfromtxt(path, delimiter=",", names=True)
    return np.atleast_1d(data)


def tracking(plant, ctrl, mode, steady_from):
    if ctrl.size == 0 or plant.size == 0:
        return None
    if mode == "lockstep":
        n = min(plant.size, ctrl.size)
        x1 = plant["x1_m"][:n]
        xd = ctrl["x_d_m"][:n]
        t = ctrl["t_s"][:n]
    else:
        # Controller samples at its own instants; the true position there, from the plant.
        x1 = np.interp(ctrl["stamp_ns"], plant["stamp_ns"], plant["x1_m"])
        xd = ctrl["x_d_m"]
        t = ctrl["t_s"]
        ok = (ctrl["stamp_ns"] >= plant["stamp_ns"][0]) & (ctrl["stamp_ns"] <= plant["stamp_ns"][-1])
        x1, xd, t = x1[ok], xd[ok], t[ok]
    e = xd - x1
    steady = e[t >= steady_from]
    return {
        "max_abs_error_m": float(np.max(np.abs(e))) if e.size else None,
        "steady_max_abs_error_m": float(np.max(np.abs(steady))) if steady.size else None,
        "steady_rms_error_m": float(np.sqrt(np.mean(steady ** 2))) if steady.size else None,
        "steady_from_s": steady_from,
        "samples": int(e.size),
    }


def merge_logs(run):
    lines = []
    for role in ("plant", "controller"):
        path = os.path.join(run, role + ".log")
        if os.path.exists(path):
            with open(path) as f:
                lines += [l.rstrip("\n") for l in f if l.strip()]
    lines.sort(key=lambda l: l[:26])
    with open(os.path.join(run, "events.log"), "w") as f:
        f.write("\n".join(lines) + "\n")
    return lines


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("run")
    ap.add_argument("--steady-from", type=float, default=4.0)
    a = ap.parse_args()
    run = a.run
    with open(os.path.join(run, "plant_summary.json")) as f:
        ps = json.load(f)
    with open(os.path.join(run, "controller_summary.json")) as f:
        cs = json.load(f)
    plant = load_csv(os.path.join(run, "plant.csv"))
    ctrl = load_csv(os.path.join(run, "controller.csv"))
    ctrl_mode = cs["controller_mode"]
    shutil.copyfile(os.path.join(run, "config.plant.toml"), os.path.join(run, "config.toml"))

    true = ps["theta_true"]
    est = cs["theta_estimate"]
    rel = {k: (est[k] / true[k] - 1.0) for k in THETA}
    ratios = {
        "theta31_over_theta33_rel_error": (est["theta31"] / est["theta33"]) / (true["theta31"] / true["theta33"]) - 1.0,
        "theta32_over_theta33_rel_error": (est["theta32"] / est["theta33"]) / (true["theta32"] / true["theta33"]) - 1.0,
    }
    summary = {
        "experiment": ps["experiment"],
        "mode": ps["mode"],
        "controller_mode": ctrl_mode,
        "seed": ps["seed"],
        "duration_s": ps["duration_s"],
        "exit_codes": {"plant": ps["exit_code"], "controller": cs["exit_code"]},
        "theta_true": true,
        "theta_estimate": est,
        "theta_rel_error": rel,
        "theta_ratios": ratios,
        "identification": cs["identification"],
        "tracking": tracking(plant, ctrl, ps["mode"], a.steady_from) if ctrl_mode != "identify" else None,
        "timing": {"plant": ps["timing"], "controller": cs["timing"]},
        "realtime": {"plant": ps["realtime"], "controller": cs["realtime"]},
        "wire": {
            "frames_written": ps["wire"]["frames_written"] + cs["wire"]["frames_written"],
            "lost": ps["wire"]["lost_frames"] + cs["wire"]["lost_frames"],
            "stale_reads": ps["wire"]["stale_reads"] + cs["wire"]["stale_reads"],
            "errors": ps["wire"]["errors"] + cs["wire"]["errors"],
            "plant_side": ps["wire"],
            "controller_side": cs["wire"],
        },
        "validity": ps["validity"],
        "safe_state_events": {"plant": ps["safe_state_events"], "controller": cs["safe_state_events"]},
        "telemetry": {"plant": ps["telemetry"], "controller": cs["telemetry"]},
    }
    merge_logs(run)
    with open(os.path.join(run, "summary.json"), "w") as f:
        json.dump(summary, f, indent=2)
    t = summary["tracking"]
    line = f"{summary['experiment']} ({summary['mode']}, {ctrl_mode})"
    if t:
        mm = lambda v, d: "n/a" if v is None else f"{v * 1e3:.{d}f} mm"  # noqa: E731
        line += (f": max |e| {mm(t['max_abs_error_m'], 3)}, steady max "
                 f"{mm(t['steady_max_abs_error_m'], 4)}, rms {mm(t['steady_rms_error_m'], 4)}")
    else:
        line += ": theta rel. error " + " ".join(f"{k[5:]}:{v*100:+.2f}%" for k, v in rel.items())
    print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
