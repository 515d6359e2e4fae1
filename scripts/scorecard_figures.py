#!/usr/bin/python3
"""The scorecard's figures of one case (scripts/scorecard.py): from a case's CSV files the
steady errors, the valve current, its chatter, the saturated fraction and a step's settling
time, or one point of the frequency response; the response's bandwidth and -90 deg crossing;
and the linearised plant's and PID's responses beside them."""
import json
import math
import os
import subprocess
import tomllib

import numpy as np

import summarize
from sweep_plan import ROOT, BIN, SweepError, nominal

STEP = {"amplitude": 0.02, "start_s": 5.0, "max_rate": 0.2}  # m, s, m/s
SETTLE_BAND = 0.02  # of the step


def figures_of(out, case, u_limit_ma, steady_from):
    plant = summarize.load_csv(os.path.join(out, "plant.csv"))
    ctrl = summarize.load_csv(os.path.join(out, "controller.csv"))
    if plant is None or ctrl is None:
        return None
    x1, ok = summarize.true_position_at_controller(plant, ctrl)
    t, xd, u = ctrl["t_s"][ok], ctrl["x_d_m"][ok], ctrl["u_ma"][ok]
    x1 = x1[ok]
    e = xd - x1
    p = case["params"]
    if p["kind"] == "frequency":
        return frequency_point(t, xd, x1, u, p["frequency_hz"], u_limit_ma)
    steady = t >= steady_from
    es, us = e[steady], u[steady]
    dt = float(np.median(np.diff(t)))
    fig = {"steady_rms_error_mm": float(np.sqrt(np.mean(es ** 2))) * 1e3,
           "steady_max_abs_error_mm": float(np.max(np.abs(es))) * 1e3,
           "peak_abs_u_ma": float(np.max(np.abs(u))),
           "steady_rms_u_ma": float(np.sqrt(np.mean(us ** 2))),
           "chatter_ma": chatter(us, dt, reference_band_hz(p.get("reference"))),
           "saturated_fraction": float(np.mean(np.abs(us) >= u_limit_ma - 1e-9)),
           "settling_s": None}
    if p.get("reference") and p["reference"].get("kind") == "step":
        fig["settling_s"] = settling(t, x1, STEP)
    return fig


def reference_band_hz(ref):
    """The band the reference occupies: its highest tone (the paper's sine: 0.5 Hz), 1 Hz for
    the trapezoid and the step (their ramps)."""
    if ref is None:
        return 1.0
    if ref.get("kind") == "multisine":
        return max(tone[1] for tone in ref["tones"])
    return ref.get("frequency_hz", 1.0)


def chatter(u, dt, band_hz):
    """RMS of the valve current above ten times the reference's band (at least 10 Hz): what a
    switching or noisy law adds, which wears a real spool."""
    if u.size < 16:
        return None
    spec = np.fft.rfft(u - np.mean(u))
    f = np.fft.rfftfreq(u.size, dt)
    hi = f >= max(10.0, 10.0 * band_hz)
    # Parseval: the one-sided spectrum's power, doubled but for the Nyquist bin.
    power = 2.0 * np.sum(np.abs(spec[hi]) ** 2) / u.size ** 2
    return float(math.sqrt(power))


def settling(t, x1, step):
    """From the step's start until the position stays within SETTLE_BAND of the step."""
    target = step["amplitude"]
    outside = np.nonzero(np.abs(x1 - target) > SETTLE_BAND * abs(target))[0]
    if outside.size == 0:
        return 0.0
    last = outside[-1]
    if last + 1 >= t.size:
        return None  # never settled
    return float(t[last + 1] - step["start_s"])


HARMONICS = 5  # the distortion counts the 2nd to the 5th harmonic of the response (below 0.45 fs)


def frequency_point(t, xd, x1, u, f, u_limit_ma):
    """x1/x_d at f from least squares over the last whole periods (the first second and the
    transient left out), with what says whether the point is linear: the peak valve current in
    that window (against u_limit_ma) and the harmonic distortion of x1 (the 2nd to the 5th
    harmonics' amplitude over the fundamental's)."""
    periods = min(5, int((t[-1] - 1.0) * f))
    sel = t >= t[-1] - periods / f
    w = 2 * math.pi * f
    # Harmonics below 0.45 of the sampling rate only: one at Nyquist is zero at every sample.
    fs = 1.0 / float(np.median(np.diff(t)))
    harmonics = max(1, min(HARMONICS, int(0.45 * fs / f)))
    cols = [np.ones(sel.sum())]
    for k in range(1, harmonics + 1):
        cols += [np.sin(k * w * t[sel]), np.cos(k * w * t[sel])]
    A = np.column_stack(cols)

    def phasors(y):
        c = np.linalg.lstsq(A, y[sel], rcond=None)[0]
        return [complex(c[2 * k], -c[2 * k - 1]) for k in range(1, harmonics + 1)]  # Re(P e^{ikwt})
    px, pd = phasors(x1), phasors(xd)
    h = px[0] / pd[0]
    peak_u = float(np.max(np.abs(u[sel])))
    return {"magnitude_db": 20 * math.log10(abs(h)), "phase_deg": math.degrees(math.atan2(h.imag, h.real)),
            "peak_u_ma": peak_u, "peak_u_fraction": peak_u / u_limit_ma,
            "distortion": math.sqrt(sum(abs(p) ** 2 for p in px[1:])) / abs(px[0])}


def frequency_response(points):
    """Points (f, figures, amplitude_m, linear) in frequency order, the phase unwrapped, up to
    the first linear one below -20 dB; and the -3 dB and -90 deg frequencies (log-interpolated)
    over the linear points alone: a point where the valve saturated measures the valve."""
    fr, last_phase = [], None
    for f, p, amplitude_m, linear in points:
        ph = p["phase_deg"]
        if last_phase is not None:
            ph -= 360.0 * round((ph - last_phase) / 360.0)
        last_phase = ph
        fr.append({"frequency_hz": f, "magnitude_db": p["magnitude_db"], "phase_deg": ph,
                   "amplitude_mm": amplitude_m * 1e3, "peak_u_ma": p["peak_u_ma"],
                   "distortion": p["distortion"], "linear": linear})
        if linear and p["magnitude_db"] < -20.0:
            break
    lin = [r for r in fr if r["linear"]]

    def crossing(key, level):
        for a, b in zip(lin, lin[1:]):
            if a[key] >= level > b[key]:
                x = (level - a[key]) / (b[key] - a[key])
                return math.exp(math.log(a["frequency_hz"]) +
                                x * (math.log(b["frequency_hz"]) - math.log(a["frequency_hz"])))
        return None
    return fr, crossing("magnitude_db", -3.0), crossing("phase_deg", -90.0)


def linear_responses(exp, sets, freqs):
    """The linearised plant (Eq. 7 at rest: x = 0, sqrt(p_s) as the orifice term) from the
    plant's own theta: x1/u normalised to its gain at 0 Hz, and PID's closed loop on it with
    one period of delay (Table 3's gains, as the pid experiment sets them)."""
    cmd = [os.path.join(BIN, "plant_theta"), "--config", exp] + sum((["--set", s] for s in sets), [])
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise SweepError(r.stderr.strip())
    th = json.loads(r.stdout)
    with open(exp, "rb") as f:
        doc = tomllib.load(f)
    ps = nominal({"_path": exp}, exp, "plant.supply_pressure_pa")
    dt = doc["experiment"].get("period_s", 1e-3)
    s = 2j * math.pi * np.asarray(freqs)
    num = th["theta24"] * th["theta33"] * math.sqrt(ps) * th["theta42"]
    den = (s + th["theta41"]) * ((s + th["theta32"]) * (s ** 2 + th["theta22"] * s + th["theta21"])
                                 + th["theta24"] * th["theta31"] * s)
    g = num / den
    g0 = num / (th["theta41"] * th["theta32"] * th["theta21"])
    with open(os.path.join(ROOT, "config", "experiments", "pid.toml"), "rb") as f:
        pid = tomllib.load(f)["controller"].get("pid", {})
    kp, ki, kd = pid.get("kp", 1000.0), pid.get("ki", 0.01), pid.get("kd", 10.0)
    tf = pid.get("derivative_filter_s", 0.002)
    c = (kp + ki / s + kd * s / (1 + tf * s)) * np.exp(-s * dt)
    t = c * g / (1 + c * g)
    return {"plant": g / g0, "pid_closed_loop": t}


