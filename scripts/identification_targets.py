#!/usr/bin/python3
"""The identification issue's targets, checked on a sweep of config/sweeps/identification_convergence.toml
(seeds 1-10, 20 s and 600 s, lock-step): prints each target, the figure and pass or fail, and
writes the same as a Markdown table with --md FILE. Exit status 1 if a target failed.

usage: identification_targets.py CASES_CSV [--md FILE]
"""
import argparse
import csv
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from rig_names import THETA  # noqa: E402
ROW24 = ["theta21", "theta23", "theta24", "theta41", "theta42"]
ROW3 = ["theta31", "theta32", "theta33"]


def load(path):
    runs = {}
    with open(path) as f:
        for r in csv.DictReader(f):
            if r.get("status", "ok") != "ok":
                continue
            key = (r["experiment"], float(r["experiment.duration_s"]), int(float(r["experiment.seed"])))
            runs[key] = {k: float(v) for k, v in r.items() if k.startswith("theta_")}
    return runs


def err(run, name):
    return abs(run[f"theta_rel_error.{name}"])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("cases")
    ap.add_argument("--md")
    a = ap.parse_args()
    runs = load(a.cases)
    seeds = sorted({s for (_, _, s) in runs})
    rows = []

    def target(what, figure, ok):
        rows.append((what, figure, ok))
        print(f"{'PASS' if ok else 'FAIL'}  {what}: {figure}")

    def info(what):
        rows.append((what, "", None))
        print(f"      {what}")

    def over(exp, dur):
        return [runs[(exp, dur, s)] for s in seeds if (exp, dur, s) in runs]

    tt20, tt600 = over("identification_two_tone", 20.0), over("identification_two_tone", 600.0)
    pairs = [(runs[("identification_two_tone", 20.0, s)], runs[("identification_two_tone", 600.0, s)])
             for s in seeds if ("identification_two_tone", 20.0, s) in runs
             and ("identification_two_tone", 600.0, s) in runs]
    # Each theta's error over the seeds (rms), at 20 s and at 600 s.
    def rms(runs_at, n):
        return math.sqrt(sum(err(r, n) ** 2 for r in runs_at) / len(runs_at))
    larger = [n for n in THETA if rms(tt600, n) > rms(tt20, n)]
    ratio = max(rms(tt600, n) / rms(tt20, n) for n in THETA)
    target("two-tone: every theta's error at 600 s no larger than at 20 s (rms over the seeds)",
           f"{len(larger)} of {len(THETA)} larger at 600 s; the largest ratio 600 s / 20 s is "
           f"{ratio:.2f}" + (f" ({', '.join(larger)})" if larger else ""), not larger)
    # Seed by seed: an estimator whose error falls as 1/sqrt(t) from zero mean gives a larger
    # |error| at 600 s than at 20 s by chance in (2/pi) atan(sqrt(20/600)) = 11.5 % of the pairs.
    worse = [(n, s) for n in THETA for s, (b, e) in zip(seeds, pairs) if err(e, n) > err(b, n)]
    chance = 2.0 / math.pi * math.atan(math.sqrt(20.0 / 600.0))
    info(f"two-tone, seed by seed: {len(worse)} of {len(THETA) * len(pairs)} (theta, seed) pairs larger "
         f"at 600 s" + (f" ({', '.join(f'{n} seed {s}' for n, s in worse[:6])}"
                        f"{', ...' if len(worse) > 6 else ''})" if worse else "") +
         f"; a consistent estimator: {100 * chance:.1f} % of independent pairs by chance")
    w24 = max(err(r, n) for r in tt600 for n in ROW24)
    target("two-tone, 600 s: rows 2 and 4 within 0.1 %", f"worst {w24 * 100:.3f} %", w24 <= 0.001)
    w22 = max(err(r, "theta22") for r in tt600)
    target("two-tone, 600 s: theta22 within 0.5 %", f"worst {w22 * 100:.3f} %", w22 <= 0.005)
    w3 = max(err(r, n) for r in tt600 for n in ROW3)
    target("two-tone, 600 s: theta31..33 within 0.5 %", f"worst {w3 * 100:.3f} %", w3 <= 0.005)
    ratio_keys = ["theta_ratios.theta31_over_theta33_rel_error", "theta_ratios.theta32_over_theta33_rel_error"]
    id_all = over("identification", 20.0) + over("identification", 600.0)
    wr = max(abs(r[k]) for r in id_all for k in ratio_keys)
    target("identification (single tone): the ratios within 0.5 % at every length", f"worst {wr * 100:.3f} %", wr <= 0.005)
    moves = []
    for s in seeds:
        b, e = runs.get(("identification", 20.0, s)), runs.get(("identification", 600.0, s))
        if b and e:
            moves += [abs((1 + e[f"theta_rel_error.{n}"]) / (1 + b[f"theta_rel_error.{n}"]) - 1) for n in ROW3]
    end = [r[f"theta_rel_error.{n}"] for r in over("identification", 600.0) for n in ROW3]
    target("identification: theta31..33 move less than 5 % between 20 s and 600 s",
           f"largest move {max(moves) * 100:.2f} %; at 600 s they end at {min(end) * 100:+.1f} % to "
           f"{max(end) * 100:+.1f} % of the plant's (theta_initial's scale, which the tone does not excite)",
           max(moves) <= 0.05)
    ad = [err(r, n) for r in over("adaptive", 600.0) for n in ROW3]
    target("adaptive, 600 s: theta31..33 within 5 %", f"worst {max(ad) * 100:.2f} %", max(ad) <= 0.05)
    ad20 = [err(r, n) for r in over("adaptive", 20.0) for n in ROW3]
    print(f"      (adaptive at 20 s: theta31..33 worst {max(ad20) * 100:.2f} %)")
    if a.md:
        with open(a.md, "w") as f:
            f.write("# Identification targets (lock-step, seeds 1-10)\n\n"
                    "`scripts/sweep.sh config/sweeps/identification_convergence.toml` then "
                    "`scripts/identification_targets.py runs/sweeps/identification_convergence/cases.csv`.\n\n"
                    "| target | figure | |\n|---|---|---|\n")
            for what, figure, ok in rows:
                if ok is None:
                    f.write(f"| {what} | | (figure) |\n")
                else:
                    f.write(f"| {what} | {figure} | {'pass' if ok else 'FAIL'} |\n")
    return 0 if all(ok is not False for _, _, ok in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
