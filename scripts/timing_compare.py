#!/usr/bin/python3
"""Compares the rig loop's wake-up latency with cyclictest's, from a timing_test.sh folder:
prints p50/p99/p99.9/max side by side with their ratio, writes timing.json and timing.png.

usage: timing_compare.py DIR
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def percentiles(hist):
    """hist: list of (bin_us, count) -> dict p50/p99/p999/max (bin upper edges)."""
    total = sum(c for _, c in hist)
    out = {}
    for key, p in (("p50", 0.5), ("p99", 0.99), ("p999", 0.999)):
        target, acc = p * total, 0
        for b, c in hist:
            acc += c
            if acc >= target:
                out[key] = b + 1
                break
    out["max"] = max(b for b, c in hist if c) + 1
    out["samples"] = total
    return out


def main(d):
    with open(os.path.join(d, "rig", "plant_summary.json")) as f:
        rig = json.load(f)
    rig_hist = [tuple(x) for x in rig["timing"]["histogram_us"]]
    rig_p = dict(rig["timing"]["wakeup_latency_us"])
    rig_p["samples"] = rig["timing"]["cycles"]
    cyc_hist, cyc_max = [], None
    with open(os.path.join(d, "cyclictest.hist")) as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            if line.startswith("#"):
                if "Max Latencies" in line:
                    cyc_max = int(line.split(":")[1].split()[0])
                continue
            parts = line.split()
            if len(parts) >= 2:
                cyc_hist.append((int(parts[0]), int(parts[1])))
    cyc_p = percentiles(cyc_hist)
    if cyc_max is not None:
        cyc_p["max"] = cyc_max
    rows = ("p50", "p99", "p999", "max")
    print(f"{'wake-up latency [us]':24s} {'rig loop':>10s} {'cyclictest':>11s} {'ratio':>7s}")
    for k in rows:
        ratio = rig_p[k] / cyc_p[k] if cyc_p[k] else float("nan")
        print(f"{k:24s} {rig_p[k]:10.1f} {cyc_p[k]:11.1f} {ratio:7.2f}")
    print(f"{'samples':24s} {rig_p['samples']:10d} {cyc_p['samples']:11d}")
    rt = rig["realtime"]
    print(f"kernel {rt['kernel']} ({rt['preemption']}), SCHED_FIFO {rt['sched_fifo']} prio {rt['priority']}, "
          f"pinned to core {rt['core']}, mlockall {rt['memory_locked']}, cpu_dma_latency {rt['cpu_dma_latency_held']}")
    print(f"paper (Fig. 6, PREEMPT_RT, logic analyser): max timing error 50 us")
    with open(os.path.join(d, "timing.json"), "w") as f:
        json.dump({"rig": rig_p, "cyclictest": cyc_p, "realtime": rt,
                   "ratio": {k: rig_p[k] / cyc_p[k] for k in rows if cyc_p[k]}}, f, indent=2)
    fig, ax = plt.subplots(figsize=(9, 4))
    for name, h in (("rig loop (plant_sim)", rig_hist), ("cyclictest", cyc_hist)):
        h = [x for x in h if x[1] > 0]
        if h:
            ax.step([b for b, _ in h], [c for _, c in h], where="post", label=name)
    ax.set_yscale("log")
    ax.set_xscale("symlog", linthresh=100)
    ax.set_xlabel("wake-up latency [us], 1 us bins")
    ax.set_ylabel("periods")
    ax.set_title(f"1 ms periodic wake-up, core {rt['core']}, {rt['kernel']} ({rt['preemption']})")
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(d, "timing.png"), dpi=110)
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    sys.exit(main(sys.argv[1]))
