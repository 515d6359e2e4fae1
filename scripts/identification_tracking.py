#!/usr/bin/python3
"""How the identifier follows a change of the plant: for a run of an experiment with
[[plant.changes]] (config/experiments/identification_plant_change.toml), the plant's true theta
before and after each change (build/bin/plant_theta), each theta's relative error at the end of
each stretch, and how long after each change each theta it moved took to come within --band
(2 %) of the new truth and stay there. Writes RUN/theta_tracking.png.

usage: identification_tracking.py RUN [--band 0.01]
"""
import argparse
import json
import os
import subprocess
import sys
import tomllib

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import summarize  # noqa: E402
from sweep_plan import BIN  # noqa: E402

THETA = summarize.THETA


def truths(config, changes):
    """The true theta of each stretch: the plant as configured, then after each change."""
    out, sets = [], []
    plant = config.get("plant", {})
    for c in [None] + changes:
        if c is not None:
            key = f"plant.{c['parameter']}"
            base = next((float(s.split("=")[1]) for s in reversed(sets) if s.startswith(key + "=")),
                        plant.get(c["parameter"]))
            sets.append(f"{key}={base * c['factor']!r}")
        cmd = [os.path.join(BIN, "plant_theta"), "--config", config["_path"]]
        for s in sets + ["plant.changes=[]"]:
            cmd += ["--set", s]
        r = subprocess.run(cmd, capture_output=True, text=True, check=True)
        out.append(json.loads(r.stdout))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("run")
    ap.add_argument("--band", type=float, default=0.02)
    a = ap.parse_args()
    path = os.path.join(a.run, "config.toml")
    with open(path, "rb") as f:
        config = tomllib.load(f)
    config["_path"] = path
    changes = config.get("plant", {}).get("changes", [])
    ctrl = summarize.load_csv(os.path.join(a.run, "controller.csv"))
    t = ctrl["t_s"]
    true = truths(config, changes)
    edges = [0.0] + [c["time_s"] for c in changes] + [float(t[-1]) + 1e-9]
    rel = np.zeros((t.size, len(THETA)))
    for s in range(len(true)):
        sel = (t >= edges[s]) & (t < edges[s + 1])
        for j, name in enumerate(THETA):
            rel[sel, j] = ctrl[name][sel] / true[s][name] - 1.0
    print(f"{a.run}: forgetting {config['controller'].get('identification', {}).get('forgetting')}")
    for s in range(len(true)):
        sel = (t >= edges[s]) & (t < edges[s + 1])
        what = "start" if s == 0 else f"{changes[s - 1]['parameter']} x{changes[s - 1]['factor']:g} at {edges[s]:g} s"
        end = rel[sel][-1]
        ts = t[sel]
        settled = []
        for j, name in enumerate(THETA):
            if s > 0 and abs(true[s][name] / true[s - 1][name] - 1.0) <= a.band:
                continue  # not moved by this change
            outside = np.nonzero(np.abs(rel[sel, j]) > a.band)[0]
            if not outside.size:
                settled.append(f"{name[5:]} 0 s")
            elif outside[-1] + 1 < ts.size:
                settled.append(f"{name[5:]} {ts[outside[-1] + 1] - edges[s]:.1f} s")
            else:
                settled.append(f"{name[5:]} never")
        print(f"  {what}: within {a.band * 100:g} % after " + ", ".join(settled) +
              f"; at {ts[-1]:.0f} s: " + " ".join(f"{n[5:]} {v * 100:+.2f}%" for n, v in zip(THETA, end)))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for j, name in enumerate(THETA):
        ax.plot(t, rel[:, j] * 100, lw=0.8, label=name)
    for e in edges[1:-1]:
        ax.axvline(e, color="grey", ls="--", lw=0.8)
    ax.set_ylim(-5, 5)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("theta against the plant's true theta now (%)")
    ax.legend(ncol=5, fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(a.run, "theta_tracking.png"), dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main())
