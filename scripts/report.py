#!/usr/bin/python3
"""Writes report/paper_vs_rig.md from a reproduce_paper.sh folder: the paper's numbers beside
the rig's, and copies the figures.

usage: report.py RUNS_DIR REPORT_DIR
"""
import csv
import json
import os
import shutil
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from rig_names import THETA  # noqa: E402
# Paper, Table 2: set value, estimate, estimate under varying load (theta24 there reads e-5).
PAPER_T2 = {
    "theta21": (1000, 1.0040e3, 1.002e3), "theta22": (0.1, 0.0846, 0.0801),
    "theta23": (0.01, 0.01, 0.0100), "theta24": (0.4901e-5, 0.4921e-5, 0.4902e-5),
    "theta31": (6.6652e10, 6.2156e10, 6.8303e10), "theta32": (372.3369, 347.2963, 381.5358),
    "theta33": (8.8794e10, 8.2822e10, 9.0988e10), "theta41": (20, 20.0821, 19.6383),
    "theta42": (0.3e-3, 0.3014e-3, 0.2953e-3),
}


def load(runs, name):
    p = os.path.join(runs, name, "summary.json")
    if not os.path.exists(p):
        return None
    with open(p) as f:
        return json.load(f)


def pct(x):
    return f"{x * 100:+.2f} %"


def rows_2_4(s):
    """Largest |relative error| of theta's rows 2 and 4."""
    e = s["theta_rel_error"]
    return max(abs(e[k]) for k in ROWS_2_4)


ROWS_2_4 = ("theta21", "theta22", "theta23", "theta24", "theta41", "theta42")


def row_3_ratios(s):
    """Largest |relative error| of row 3's ratios theta31/theta33 and theta32/theta33 (the
    single tone identifies row 3 only up to a common scale)."""
    return max(abs(v) for v in s["theta_ratios"].values())


def seed_references(runs):
    """The lock-step references over seeds (config/sweeps/realtime_references.toml): per
    (experiment, clock error in ppm) the list of (rows 2 and 4, row 3 ratios) of each seed."""
    p = os.path.join(runs, "seeds", "cases.csv")
    if not os.path.exists(p):
        return {}
    refs = {}
    with open(p) as f:
        for r in csv.DictReader(f):
            if r["status"] != "ok":
                continue
            key = (r["experiment"], float(r["wire.clock_error_ppm"]))
            rows = max(abs(float(r["theta_rel_error." + k])) for k in ROWS_2_4)
            ratios = max(abs(float(r[c])) for c in r if c.startswith("theta_ratios."))
            refs.setdefault(key, []).append((rows, ratios))
    return refs


def realtime_against_lockstep(runs):
    """The section that shows whether lock-step predicts real time, with the targets of the
    timing work; also printed by reproduce_paper.sh."""
    L = ["## Real time against lock-step", "",
         "Lock-step models the two computers' timing deterministically (the controller samples half a "
         "period after the plant, the plant applies each command from its next sample, and on free clocks "
         "with a rate error the controller's instants slip against the plant's: a sample now and then read "
         "twice or missed); the controller compensates for that timing. The runs at 100 ppm are set beside "
         "lock-step runs at 100 ppm. Real-time figures are outside stall windows (a stall: a wake-up "
         "later than one period; the window: the 100 ms after it); the overall figures are in the table "
         "above.", "",
         "| run | lock-step steady rms [mm] | real time, outside stalls [mm] | ratio | target | met |",
         "|---|---|---|---|---|---|"]
    checks = []
    # Each real-time run beside the lock-step run of the same clocks (lock-step models the
    # drift of free clocks as well): the absolute target, and lock-step's prediction (1.5x).
    for ls, rt, target in (("backstepping_table5", "backstepping_table5_realtime", 0.005e-3),
                           ("adaptive", "adaptive_realtime", 0.01e-3),
                           ("backstepping_table5_100ppm", "backstepping_table5_realtime_100ppm", 0.0075e-3)):
        a, b = load(runs, ls), load(runs, rt)
        if not a or not b or not a["tracking"] or not b["tracking"]:
            continue
        x = a["tracking"]["steady_rms_error_m"]
        y = b["tracking"]["steady_stall_free_rms_error_m"]
        met = y is not None and y <= target
        predicted = y is not None and y <= 1.5 * x
        checks += [(rt, met), (rt + " within 1.5x of lock-step", predicted)]
        L.append(f"| {rt} | {x * 1e3:.4f} | {y * 1e3:.4f} | {y / x:.2f} (<= 1.5: "
                 f"{'yes' if predicted else 'no'}) | <= {target * 1e3:.4f} mm | {'yes' if met else 'no'} |")
    refs = seed_references(runs)
    L += ["", "Identification: the largest |relative error| of theta's rows 2 and 4 and of row 3's ratios. "
          "A real-time run's ADC noise is seeded, but every held or extra read draws from the stream, so "
          "after its first stall the noise is another draw than the lock-step run's of the same seed; the "
          "target (within 2x of lock-step) is taken against the median over 10 seeds of lock-step on the "
          "same clocks (`config/sweeps/realtime_references.toml`), with their range; the same-seed "
          "lock-step run is beside it.", "",
          "| identification | lock-step, 10 seeds: rows 2, 4 median (min..max) | same seed | real time | "
          "ratio to median | lock-step row 3 ratios median (min..max) | same seed | real time | "
          "ratio to median | met (both <= 2x) |",
          "|---|---|---|---|---|---|---|---|---|---|"]
    for ls, rt, exp, ppm in (("ident_const_100ppm", "ident_const_realtime", "identification", 100.0),
                             ("ident_two_tone_100ppm", "ident_two_tone_realtime", "identification_two_tone", 100.0),
                             ("adaptive", "adaptive_realtime", "adaptive", 0.0)):
        a, b, seeds = load(runs, ls), load(runs, rt), refs.get((exp, ppm))
        if not a or not b or not seeds:
            continue
        med = statistics.median(r for r, _ in seeds)
        med3 = statistics.median(r for _, r in seeds)
        y, y3 = rows_2_4(b), row_3_ratios(b)
        met = y <= 2 * med and y3 <= 2 * med3
        checks.append((rt + " theta", met))

        def span(i):
            return f"{pct(min(s[i] for s in seeds))}..{pct(max(s[i] for s in seeds))}"
        L.append(f"| {rt} | {pct(med)} ({span(0)}) | {pct(rows_2_4(a))} | {pct(y)} | {y / med:.1f} "
                 f"| {pct(med3)} ({span(1)}) | {pct(row_3_ratios(a))} | {pct(y3)} | {y3 / med3:.1f} "
                 f"| {'yes' if met else 'no'} |")
    L.append("")
    for name, met in checks:
        print(f"target {name}: {'met' if met else 'NOT met'}")
    return L


def main(runs, report):
    os.makedirs(report, exist_ok=True)
    figs = os.path.join(report, "figures")
    os.makedirs(figs, exist_ok=True)
    L = ["# The paper's experiments on the rig", "",
         "Generated by `scripts/reproduce_paper.sh` (numbers from one run on the machine named in the "
         "timing section). Lock-step runs are deterministic (seed 42): the same command gives the same "
         "figures. Tracking error e = x_d - x1 uses the plant's true position.", ""]

    tfile = os.path.join(runs, "timing", "timing.json")
    if os.path.exists(tfile):
        with open(tfile) as f:
            t = json.load(f)
        rt = t["realtime"]
        L += ["## Timing (paper Sec. 5.2, Fig. 5-6)", "",
              f"1 ms periodic loop, core {rt['core']}, kernel `{rt['kernel']}` ({rt['preemption']}), "
              f"SCHED_FIFO {rt['sched_fifo']} (priority {rt['priority']}), mlockall {rt['memory_locked']}, "
              f"cpu_dma_latency held {rt['cpu_dma_latency_held']}.", "",
              "| wake-up latency [us] | paper (PREEMPT_RT, logic analyser) | rig loop | cyclictest, same core | rig / cyclictest |",
              "|---|---|---|---|---|"]
        for k in ("p50", "p99", "p999", "max"):
            paper = "max timing error 50" if k == "max" else ""
            L.append(f"| {k} | {paper} | {t['rig'][k]:.0f} | {t['cyclictest'][k]:.0f} | {t['rig'][k] / t['cyclictest'][k]:.2f} |")
        for k, label in (("over_100us", "wake-ups > 100 us"), ("over_1ms", "wake-ups > 1 ms"),
                         ("samples", "samples")):
            if k in t["rig"]:
                L.append(f"| {label} | | {t['rig'][k]} | {t['cyclictest'][k]} | |")
        L += ["", f"The two ran interleaved in {t.get('blocks', 1)} blocks on the same core, so that both saw "
              "the same weather of this shared machine; percentiles are over all samples of each side "
              "(samples past the 5 ms histograms counted at the top). The rig's loop runs every period it "
              "missed after a stall, each recording its own lateness; cyclictest skips them.", "",
              "![timing](figures/timing.png)", ""]
        shutil.copyfile(os.path.join(runs, "timing", "timing.png"), os.path.join(figs, "timing.png"))

    runs_t2 = [("ident_const", "constant load, SVF"), ("ident_varying", "varying load, SVF"),
               ("ident_two_tone", "two-tone, SVF"), ("ident_paper_method", "constant load, backward difference (paper's method)")]
    got = {n: load(runs, n) for n, _ in runs_t2}
    L += ["## Identification (paper Sec. 5.3, Table 2, Fig. 9-10)", "",
          "Relative error of the final estimate against the plant's true theta (20 s, u = 10 sin(2 pi t) mA "
          "unless two-tone: u = 4 sin(2 pi t) + 3 sin(2 pi (3 + sqrt 5) t) mA).", "",
          "| theta | set value | paper | paper, varying load | " + " | ".join(d for _, d in runs_t2) + " |",
          "|---|---|---|---|" + "---|" * len(runs_t2)]
    for k in THETA:
        sv, pe, pv = PAPER_T2[k]
        row = f"| {k} | {sv:.5g} | {pct(pe / sv - 1)} | {pct(pv / sv - 1)} |"
        for n, _ in runs_t2:
            s = got[n]
            row += f" {pct(s['theta_rel_error'][k]) if s else 'n/a'} |"
        L.append(row)
    row = "| theta31/theta33 | | -0.01 % | ... |"
    L.append("| theta31/theta33 | | " + pct((6.2156 / 8.2822) / (6.6652 / 8.8794) - 1) + " | " +
             pct((6.8303 / 9.0988) / (6.6652 / 8.8794) - 1) + " |" +
             "".join(f" {pct(got[n]['theta_ratios']['theta31_over_theta33_rel_error']) if got[n] else 'n/a'} |" for n, _ in runs_t2))
    L.append("| theta32/theta33 | | " + pct((347.2963 / 8.2822e10) / (372.3369 / 8.8794e10) - 1) + " | " +
             pct((381.5358 / 9.0988e10) / (372.3369 / 8.8794e10) - 1) + " |" +
             "".join(f" {pct(got[n]['theta_ratios']['theta32_over_theta33_rel_error']) if got[n] else 'n/a'} |" for n, _ in runs_t2))
    L += ["", "With the single tone, theta31..theta33 are identifiable only as ratios (their columns are nearly "
          "collinear): the rig's ratios are exact while the common scale stays where the prior put it; the paper's "
          "row-3 estimates likewise share one scale factor. The two-tone input recovers the absolute values.", ""]
    for n, _ in runs_t2[:3]:
        src = os.path.join(runs, n, "theta.png")
        if os.path.exists(src):
            shutil.copyfile(src, os.path.join(figs, f"{n}_theta.png"))
            L.append(f"![{n}](figures/{n}_theta.png)")
    L.append("")

    L += ["## PID and backstepping (paper Sec. 5.4, Fig. 11-13) and the adaptive loop", "",
          "x_d = 0.05 sin(pi t) m from rest; steady state from t = 4 s.", "",
          "| run | paper | max abs e [mm] | steady max [mm] | steady rms [mm] | steady rms outside stalls [mm] |",
          "|---|---|---|---|---|---|"]
    paper_track = {"pid": "max ~15 mm, then ~5 mm", "backstepping_table4": "within 20 mm",
                   "backstepping_table5": "7 mm initial, < 0.5 mm steady", "adaptive": "(Steps 1-4, no figure)",
                   "backstepping_table5_realtime": "7 mm initial, < 0.5 mm steady",
                   "adaptive_realtime": "(Steps 1-4, no figure)"}
    for n, paper in paper_track.items():
        s = load(runs, n)
        if not s or not s["tracking"]:
            continue
        tr = s["tracking"]
        f = lambda v: "n/a" if v is None else f"{v * 1e3:.4f}"  # noqa: E731
        calm = f(tr.get("steady_stall_free_rms_error_m")) if s["mode"] == "realtime" else "(no stalls)"
        L.append(f"| {n} ({s['mode']}) | {paper} | {f(tr['max_abs_error_m'])} | {f(tr['steady_max_abs_error_m'])} | "
                 f"{f(tr['steady_rms_error_m'])} | {calm} |")
        src = os.path.join(runs, n, "tracking.png")
        if os.path.exists(src):
            shutil.copyfile(src, os.path.join(figs, f"{n}_tracking.png"))
    L.append("")
    for n in paper_track:
        if os.path.exists(os.path.join(figs, f"{n}_tracking.png")):
            L.append(f"![{n}](figures/{n}_tracking.png)")
    L.append("")
    L += realtime_against_lockstep(runs)
    v = load(runs, "ident_const")
    if v:
        va = v["validity"]
        L += ["## Validity of the paper's model", "",
              f"The identification input drives the published model to a peak stroke of {va['peak_abs_position_m'] * 1e3:.0f} mm and "
              f"|p_L| up to {va['peak_abs_load_pressure_pa'] / 1e6:.1f} MPa, above the {va['supply_pressure_pa'] / 1e6:.0f} MPa supply "
              f"for {va['overpressure_time_s']:.2f} s of 20 s ({va['overpressure_samples']} samples): the |.| under the root "
              "hides it. `config/plant/physical.toml` turns on end stops and a physical orifice.", ""]
    with open(os.path.join(report, "paper_vs_rig.md"), "w") as f:
        f.write("\n".join(L) + "\n")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    sys.exit(main(sys.argv[1], sys.argv[2]))
