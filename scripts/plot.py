#!/usr/bin/python3
"""PNG plots of a run folder (after summarize.py): tracking, theta estimates against truth
(as the paper's Fig. 9-10), valve current, load pressure and the timing histograms. A run cut
short by a crash is drawn up to the crash (what each side recorded).

usage: plot.py RUN_DIR
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import tomllib  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from summarize import THETA, load_csv, true_position_at_controller  # noqa: E402
from axes_figures import plot as plot_axes  # noqa: E402


def main(run):
    plant = load_csv(os.path.join(run, "plant.csv"))
    ctrl = load_csv(os.path.join(run, "controller.csv"))
    with open(os.path.join(run, "summary.json")) as f:
        s = json.load(f)
    if plant is None or ctrl is None:
        print("plot.py: nothing to plot (a side recorded no telemetry)", file=sys.stderr)
        return 1
    title = f"{s['experiment']} ({s['mode']}, {s['controller_mode']}, seed {s['seed']})"
    if not s.get("complete", True):
        title += " - INCOMPLETE"

    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    ax[0].plot(plant["t_s"], plant["x1_m"] * 1e3, label="x1 (plant, true)")
    if s["controller_mode"] != "identify":
        ax[0].plot(ctrl["t_s"], ctrl["x_d_m"] * 1e3, "--", label="x_d (reference)")
        # The true position at the controller's sample instants (by CLOCK_MONOTONIC: the two
        # processes count time from their own starts).
        x1, _ = true_position_at_controller(plant, ctrl)
        ax[1].plot(ctrl["t_s"], (ctrl["x_d_m"] - x1) * 1e3)
        ax[1].set_ylabel("e = x_d - x1 [mm]")
    else:
        ax[1].plot(ctrl["t_s"], ctrl["u_ma"])
        ax[1].set_ylabel("u [mA]")
    ax[0].set_ylabel("position [mm]")
    ax[0].legend()
    ax[1].set_xlabel("t [s]")
    ax[0].set_title(title)
    fig.tight_layout()
    fig.savefig(os.path.join(run, "tracking.png"), dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(3, 3, figsize=(12, 8), sharex=True)
    for a, name in zip(axes.flat, THETA):
        a.plot(ctrl["t_s"], ctrl[name], label="estimate")
        a.plot(plant["t_s"], plant[name], "--", label="true")
        a.set_title(name)
        a.ticklabel_format(axis="y", style="sci", scilimits=(-3, 3))
    axes[0, 0].legend()
    for a in axes[-1]:
        a.set_xlabel("t [s]")
    fig.suptitle("theta estimates against the plant's true values - " + title)
    fig.tight_layout()
    fig.savefig(os.path.join(run, "theta.png"), dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    ax[0].plot(ctrl["t_s"], ctrl["u_ma"], label="controller output")
    ax[0].plot(plant["t_s"], plant["u_applied_ma"], alpha=0.7, label="applied by the plant")
    ax[0].set_ylabel("valve current [mA]")
    ax[0].legend()
    ax[1].plot(plant["t_s"], plant["x3_pa"] / 1e6)
    if s.get("validity"):
        ps = s["validity"]["supply_pressure_pa"] / 1e6
        ax[1].axhline(ps, color="r", ls=":", label="+-p_s")
        ax[1].axhline(-ps, color="r", ls=":")
    ax[1].set_ylabel("load pressure [MPa]")
    ax[1].set_xlabel("t [s]")
    ax[1].legend()
    fig.tight_layout()
    fig.savefig(os.path.join(run, "valve_pressure.png"), dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(9, 4))
    for role in ("plant", "controller"):
        if not s["timing"].get(role):
            continue
        h = np.array(s["timing"][role]["histogram_us"]).reshape(-1, 2)
        if h.size:
            ax.step(h[:, 0], h[:, 1], where="post", label=role)
    ax.set_yscale("log")
    ax.set_xlabel("wake-up latency [us] (1 us bins)")
    ax.set_ylabel("cycles")
    ax.set_title("loop wake-up latency - " + title)
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(run, "timing.png"), dpi=110)
    plt.close(fig)
    if s.get("axes"):  # a multi-axis run: each actuator and the pose (axes_figures.py)
        with open(os.path.join(run, "config.toml"), "rb") as f:
            config = tomllib.load(f)
        plot_axes(os.path.join(run, "axes.png"), plant, ctrl, config, s["axes"]["steady_from_s"])
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    sys.exit(main(sys.argv[1]))
