#!/usr/bin/python3
"""The scorecard's outputs (scripts/scorecard.py): scorecard.md (the cases, the frequency
response in the linear range, the failed cases, the table beside the baselines), bode.png and
errors.png."""
import math
import os

import numpy as np

from scorecard_figures import SETTLE_BAND

FR_AMPLITUDE_M = 0.001
# The linear range: a point counts when its peak command stays below this fraction of the
# limit; above it the sine is run again smaller, down to MIN_AMPLITUDE_M (about six LSB of the
# position's ADC), in at most AMPLITUDE_ROUNDS runs a frequency.
LINEAR_FRACTION = 0.8
MIN_AMPLITUDE_M = 5e-5


def fmt(v, digits=4):
    if v is None:
        return "-"
    if isinstance(v, float) and not math.isfinite(v):
        return str(v)
    return f"{v:.{digits}g}"


def bandwidth(card):
    if card["bandwidth_hz"] is not None:
        return f"{fmt(card['bandwidth_hz'], 3)} Hz"
    lin = [r for r in card["frequency_response"] if r["linear"]]
    return f"not reached by {lin[-1]['frequency_hz']:g} Hz" if lin else "not measured"


def minus_90(card):
    if card["minus_90_deg_hz"] is not None:
        return f"at {fmt(card['minus_90_deg_hz'], 3)} Hz"
    lin = [r for r in card["frequency_response"] if r["linear"]]
    return f"not reached by {lin[-1]['frequency_hz']:g} Hz" if lin else "not measured"


def write_md(folder, card, baselines, u_limit):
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
    sat = card["saturation_limited_hz"]
    L += ["", f"**Frequency response** (x1/x_d, stepped sines of {FR_AMPLITUDE_M * 1e3:g} mm, made "
          f"smaller at a frequency until the peak command stays below {LINEAR_FRACTION * 100:g} % of "
          f"the {fmt(u_limit, 3)} mA limit, down to {MIN_AMPLITUDE_M * 1e3:g} mm): -3 dB bandwidth "
          f"{bandwidth(card)}, -90 deg {minus_90(card)}, over the linear points "
          f"alone (`bode.png`). Saturation-limited: " +
          (f"from {sat:g} Hz the {FR_AMPLITUDE_M * 1e3:g} mm sine drives the valve beyond "
           f"{LINEAR_FRACTION * 100:g} % of its limit." if sat is not None else
           f"the {FR_AMPLITUDE_M * 1e3:g} mm sine stays in the linear range at every frequency."),
          "", "| f (Hz) | amplitude (mm) | peak u (mA) | distortion (%) | magnitude (dB) | phase (deg) "
          "| linearised plant x1/u, normalised (dB) | |",
          "|---|---|---|---|---|---|---|---|"]
    lin = card["linear"]["plant"] if card["linear"] else None
    for i, r in enumerate(card["frequency_response"]):
        plant = f"{20 * math.log10(abs(lin[i])):.2f}" if lin is not None else ""
        flag = "" if r["linear"] else "saturated: left out"
        L.append(f"| {r['frequency_hz']:g} | {r['amplitude_mm']:.3g} | {r['peak_u_ma']:.2f} | "
                 f"{r['distortion'] * 100:.2f} | {r['magnitude_db']:.2f} | {r['phase_deg']:.1f} | "
                 f"{plant} | {flag} |")
    if card["failed"]:
        L += ["", "## Failed cases", "", "| case | status | why |", "|---|---|---|"]
        L += [f"| {x['case']} | {x['status']} | {x['why']} |" for x in card["failed"]]
    if baselines:
        names = [card["name"]] + [b["name"] for b in baselines]
        L += ["", "## Beside backstepping (Table 5) and PID (Table 3)", "",
              "Steady RMS error (mm), per case:", "",
              "| case | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
        for i, r in enumerate(card["cases"]):
            row = [r] + [b["cases"][i] for b in baselines]
            L.append(f"| {r['params']['name']} | " + " | ".join(
                fmt(x["figures"]["steady_rms_error_mm"]) if x["figures"] else x["status"] for x in row) + " |")
        L.append("| -3 dB bandwidth, linear range | " + " | ".join(bandwidth(c) for c in [card] + baselines) + " |")
        L.append("| saturation-limited from (Hz) | " + " | ".join(
            fmt(c["saturation_limited_hz"], 3) if c["saturation_limited_hz"] is not None else "not reached"
            for c in [card] + baselines) + " |")
        L.append("| chatter, the experiment's reference (mA) | " + " | ".join(
            fmt(c["cases"][0]["figures"]["chatter_ma"]) if c["cases"][0]["figures"] else "-"
            for c in [card] + baselines) + " |")
    with open(os.path.join(folder, "scorecard.md"), "w") as f:
        f.write("\n".join(L) + "\n")


def write_plots(folder, card, baselines):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (am, ap) = plt.subplots(2, 1, figsize=(8.5, 7.5), sharex=True)
    styles = [dict(color="C0", ls="-", marker="o", ms=6, lw=1.8, zorder=4),
              dict(color="C1", ls="--", marker="s", ms=4, lw=1.4, zorder=3),
              dict(color="C2", ls="-.", marker="^", ms=4, lw=1.4, zorder=2)]
    marked = False
    for c, st in zip([card] + baselines, styles):
        fr = c["frequency_response"]
        if not fr:
            continue
        f = np.array([r["frequency_hz"] for r in fr])
        m = np.array([r["magnitude_db"] for r in fr])
        ph = np.array([r["phase_deg"] for r in fr])
        ok = np.array([r["linear"] for r in fr])
        # The curve through the linear points; a saturated point is drawn apart, crossed.
        am.semilogx(f[ok], m[ok], label=c["name"], **st)
        ap.semilogx(f[ok], ph[ok], **st)
        if (~ok).any():
            kw = dict(color=st["color"], marker="x", ms=9, mew=2, ls="none", zorder=5)
            am.semilogx(f[~ok], m[~ok], label=None if marked else "saturated (left out)", **kw)
            ap.semilogx(f[~ok], ph[~ok], **kw)
            marked = True
    if card["linear"]:
        f = np.array([r["frequency_hz"] for r in card["frequency_response"]])
        for key, label, color, ls in (("plant", "linearised plant x1/u (normalised)", "0.55", "-"),
                                      ("pid_closed_loop", "PID on the linearised plant", "k", ":")):
            h = np.asarray(card["linear"][key])
            am.semilogx(f, 20 * np.log10(np.abs(h)), color=color, ls=ls, lw=1.0, label=label, zorder=1)
            ap.semilogx(f, np.degrees(np.unwrap(np.angle(h))), color=color, ls=ls, lw=1.0, zorder=1)
    am.axhline(-3, color="firebrick", lw=0.9, ls="--")
    am.annotate("-3 dB", xy=(0.01, -3), xycoords=("axes fraction", "data"), va="bottom",
                color="firebrick", fontsize=8)
    ap.axhline(-90, color="firebrick", lw=0.9, ls="--")
    ap.annotate("-90 deg", xy=(0.01, -90), xycoords=("axes fraction", "data"), va="bottom",
                color="firebrick", fontsize=8)
    # The closed loops near 0 dB set the scale; the open-loop plant's fall is clipped.
    am.set_ylim(-25, 6)
    ap.set_ylim(-300, 30)
    ap.set_yticks(range(-270, 31, 45))
    for a in (am, ap):
        a.grid(True, which="major", lw=0.6, alpha=0.6)
        a.grid(True, which="minor", lw=0.3, alpha=0.4)
    am.set_ylabel("|x1/x_d| (dB)")
    ap.set_ylabel("phase (deg)")
    ap.set_xlabel("frequency (Hz)")
    am.legend(fontsize=8, loc="lower left")
    am.set_title(f"Closed-loop frequency response in the linear range, lock-step ({card['name']})")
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
