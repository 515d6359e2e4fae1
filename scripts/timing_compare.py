#!/usr/bin/python3
"""Compares the rig loop's wake-up latency with cyclictest's, from a timing_test.sh folder of
interleaved blocks (rig1/, cyclictest1.hist, rig2/, ...): pools each side's histograms, counts
the samples past the 5 ms histogram range (the rig's last bin, cyclictest's overflow counter)
so that both sides' percentiles come from all their samples the same way, and prints
p50/p99/p99.9/max with their ratio and the wake-ups later than 100 us and 1 ms. Writes
timing.json and timing.png.

usage: timing_compare.py DIR
"""
import glob
import json
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

RANGE_US = 5000  # both histograms: 1 us bins below this; above it only a count


def figures(hist, overflows, max_us):
    """hist: {bin_us: count} below RANGE_US; overflows: samples at or above it."""
    total = sum(hist.values()) + overflows
    out = {"samples": total, "overflows": overflows}
    bins = sorted(hist.items())
    for key, p in (("p50", 0.5), ("p99", 0.99), ("p999", 0.999)):
        target, acc, value = p * total, 0, float(RANGE_US)  # past the range if not reached
        for b, c in bins:
            acc += c
            if acc >= target:
                value = b + 1
                break
        out[key] = value
    out["max"] = max_us
    out["over_100us"] = sum(c for b, c in bins if b >= 100) + overflows
    out["over_1ms"] = sum(c for b, c in bins if b >= 1000) + overflows
    return out


def rig_side(d):
    hist, overflows, max_us, blocks = {}, 0, 0.0, []
    for path in sorted(glob.glob(os.path.join(d, "rig*", "plant_summary.json"))):
        with open(path) as f:
            s = json.load(f)
        t = s["timing"]
        for b, c in t["histogram_us"]:
            if b >= RANGE_US - 1:  # the rig's last bin holds everything from 4999 us on
                overflows += c
            else:
                hist[b] = hist.get(b, 0) + c
        max_us = max(max_us, t["wakeup_latency_us"]["max"])
        blocks.append(s)
    return hist, overflows, max_us, blocks


def cyclictest_side(d):
    hist, overflows, max_us = {}, 0, 0.0
    for path in sorted(glob.glob(os.path.join(d, "cyclictest*.hist"))):
        with open(path) as f:
            for line in f:
                line = line.strip()
                if not line:
                    continue
                if line.startswith("#"):
                    if "Max Latencies" in line:
                        max_us = max(max_us, float(line.split(":")[1].split()[0]))
                    elif "Histogram Overflows" in line:
                        overflows += int(re.findall(r"\d+", line.split(":")[1])[0])
                    continue
                parts = line.split()
                if len(parts) >= 2:
                    b, c = int(parts[0]), int(parts[1])
                    hist[b] = hist.get(b, 0) + c
    return hist, overflows, max_us


def main(d):
    rig_hist, rig_over, rig_max, blocks = rig_side(d)
    if not blocks:
        print(f"timing_compare.py: no rig*/plant_summary.json in {d}", file=sys.stderr)
        return 2
    cyc_hist, cyc_over, cyc_max = cyclictest_side(d)
    rig_p = figures(rig_hist, rig_over, rig_max)
    cyc_p = figures(cyc_hist, cyc_over, cyc_max)
    rows = ("p50", "p99", "p999", "max")
    print(f"{len(blocks)} interleaved blocks each")
    print(f"{'wake-up latency [us]':24s} {'rig loop':>10s} {'cyclictest':>11s} {'ratio':>7s}")
    for k in rows:
        ratio = rig_p[k] / cyc_p[k] if cyc_p[k] else float("nan")
        print(f"{k:24s} {rig_p[k]:10.1f} {cyc_p[k]:11.1f} {ratio:7.2f}")
    for k, label in (("over_100us", "wake-ups > 100 us"), ("over_1ms", "wake-ups > 1 ms"),
                     ("overflows", "past 5 ms (overflows)"), ("samples", "samples")):
        print(f"{label:24s} {rig_p[k]:10d} {cyc_p[k]:11d}")
    rt = blocks[0]["realtime"]
    print(f"kernel {rt['kernel']} ({rt['preemption']}), SCHED_FIFO {rt['sched_fifo']} prio {rt['priority']}, "
          f"pinned to core {rt['core']}, mlockall {rt['memory_locked']}, cpu_dma_latency {rt['cpu_dma_latency_held']}")
    print("paper (Fig. 6, PREEMPT_RT, logic analyser): max timing error 50 us")
    with open(os.path.join(d, "timing.json"), "w") as f:
        json.dump({"blocks": len(blocks), "rig": rig_p, "cyclictest": cyc_p, "realtime": rt,
                   "ratio": {k: rig_p[k] / cyc_p[k] for k in rows if cyc_p[k]}}, f, indent=2)
    fig, ax = plt.subplots(figsize=(9, 4))
    for name, h in (("rig loop (plant_sim)", rig_hist), ("cyclictest", cyc_hist)):
        h = sorted((b, c) for b, c in h.items() if c > 0)
        if h:
            ax.step([b for b, _ in h], [c for _, c in h], where="post", label=name)
    ax.set_yscale("log")
    ax.set_xscale("symlog", linthresh=100)
    ax.set_xlabel("wake-up latency [us], 1 us bins")
    ax.set_ylabel("periods")
    ax.set_title(f"1 ms periodic wake-up, core {rt['core']}, {rt['kernel']} ({rt['preemption']}), pooled")
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(d, "timing.png"), dpi=110)
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    sys.exit(main(sys.argv[1]))
