"""A run folder's telemetry read and reduced: its CSV files and summaries, the stall windows of
either side, the tracking error against the plant's true position at the controller's
instants, the valve current (summarize.py writes summary.json from them)."""
import json
import os
import signal
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from rig_names import PHASE  # noqa: E402


def load_csv(path):
    """The rows of a telemetry file; a last line cut short by a crash is dropped. A run
    recorded without its CSV (rig.recordings) is read from its HDF5 file of the same name."""
    if not os.path.exists(path):
        h5 = os.path.splitext(path)[0] + ".h5"
        return load_hdf5(h5) if os.path.exists(h5) else None
    with open(path) as f:
        lines = f.read().splitlines()
    if len(lines) < 2:
        return None
    width = lines[0].count(",")
    rows = [l for l in lines[1:] if l.count(",") == width and not l.endswith(",")]
    if not rows:
        return None
    # loadtxt's C parser: five times faster than genfromtxt, which a sweep of many runs feels.
    names = lines[0].split(",")
    try:
        values = np.loadtxt(rows, delimiter=",", ndmin=2)
    except ValueError:  # a damaged row: keep the ones that parse
        values = np.array([r for r in (_parse_row(l) for l in rows) if r is not None])
        if values.size == 0:
            return None
    return np.rec.fromarrays(values.T, names=names)


def load_hdf5(path):
    """The rows of a recording's HDF5 file (recording/hdf5_writer.hpp), as load_csv's: its
    columns in the CSV's order, as doubles."""
    import h5py  # only where a run has no CSV
    try:
        with h5py.File(path, "r") as f:
            names = f.attrs["columns"].split(",")
            values = [np.asarray(f[n][()], dtype=float) for n in names]
    except (OSError, KeyError):  # a killed writer's file: nothing of it can be trusted
        return None
    if not values or len(values[0]) == 0:
        return None
    return np.rec.fromarrays(values, names=names)


def _parse_row(line):
    try:
        return [float(v) for v in line.split(",")]
    except ValueError:
        return None


def load_json(path):
    if not os.path.exists(path):
        return None
    with open(path) as f:
        return json.load(f)


def ended(code):
    """How a process ended, from the shell's exit status."""
    if code is None:
        return None
    if code > 128:
        try:
            return {"signal": signal.Signals(code - 128).name}
        except ValueError:
            return {"exit_code": code}
    return {"exit_code": code}


STALL_WINDOW_S = 0.1  # tracking is also reported outside this long after each stall


def stall_times(rows, period_s):
    """CLOCK_MONOTONIC times (s) of a side's stalls: wake-ups later than one period, or
    periods that the loop skipped (a gap in its sample times). The two processes count their
    own time from their own starts, so stalls are placed by stamp."""
    if rows is None or rows.size < 2 or "latency_us" not in rows.dtype.names:
        return np.array([])
    late = rows["latency_us"] > period_s * 1e6
    gap = np.concatenate([[False], np.diff(rows["t_s"]) > 1.5 * period_s])
    # A stall begins at the deadline the loop missed (its stamp less its lateness), and its
    # effect reaches the peer's samples of the period before; the window opens a period early.
    began = rows["stamp_ns"] - rows["latency_us"] * 1e3 - period_s * 1e9
    return began[late | gap] / 1e9


def stalls_of_both(plant, ctrl, period_s):
    """The stalls of either side, by time (s, CLOCK_MONOTONIC), sorted."""
    return np.union1d(stall_times(plant, period_s), stall_times(ctrl, period_s))


def outside_stalls(t, stalls):
    """Mask of the times t not within STALL_WINDOW_S after a stall."""
    keep = np.ones(t.shape, dtype=bool)
    for ts in stalls:
        keep &= ~((t >= ts) & (t < ts + STALL_WINDOW_S))
    return keep


def error_figures(abs_e, prefix):
    if abs_e.size == 0:
        return {f"{prefix}rms_error_m": None, f"{prefix}p50_abs_error_m": None,
                f"{prefix}p99_abs_error_m": None, f"{prefix}max_abs_error_m": None}
    return {f"{prefix}rms_error_m": float(np.sqrt(np.mean(abs_e ** 2))),
            f"{prefix}p50_abs_error_m": float(np.percentile(abs_e, 50)),
            f"{prefix}p99_abs_error_m": float(np.percentile(abs_e, 99)),
            f"{prefix}max_abs_error_m": float(np.max(abs_e))}


def instants_ns(rows):
    """CLOCK_MONOTONIC of each row's sample instant (lock-step: the plant's sample clock).
    A row's stamp is its write, later by the wake-up's lateness: a plant sample written 0.9 ms
    late, placed by its stamp, put a 0.05 mm error into the tracking that was not there. Run
    folders from before the column: the stamp."""
    return rows["instant_ns"] if "instant_ns" in rows.dtype.names else rows["stamp_ns"]


def true_position_at_controller(plant, ctrl):
    """The plant's true x1 at the controller's sample instants (interpolated between the
    plant's), and the mask of the controller's instants within the plant's run."""
    pt, ct = instants_ns(plant), instants_ns(ctrl)
    return np.interp(ct, pt, plant["x1_m"]), (ct >= pt[0]) & (ct <= pt[-1])


# The plant.csv column of the paper's outputs, by signal source (docs/telemetry.md).
PLANT_COLUMNS = {"position": "x1_m", "velocity": "x2_m_s", "load_pressure": "x3_pa",
                 "spool_position": "x4_m", "load_force": "load_force_n"}


def output_column(config, output):
    """The plant.csv column of the true value of sensor signal `output`: its source's (a
    paper's output, or an FMU variable recorded as fmu_<name>), from the run's signal table."""
    for s in config.get("signals", []):
        if s.get("name") == output and s.get("direction") == "sensor":
            source = s.get("source", output)
            if config.get("plant", {}).get("model") == "multi_axis":
                return source  # a multi-axis plant's outputs are plant.csv's columns by name
            return PLANT_COLUMNS.get(source, "fmu_" + source)
    return PLANT_COLUMNS.get(output)


def tracking(plant, ctrl, mode, steady_from, period_s, output="position", config=None):
    """The tracking figures: x_d_m (the rig's reference, or a law's own: its controller summary's
    `tracks`) against the true value of the output signal it is for (position: x1), in that
    signal's unit (the keys keep _m)."""
    if ctrl is None or plant is None or ctrl.size == 0 or plant.size == 0:
        return None
    if output != "position":
        col = output_column(config or {}, output)
        if col is None or col not in plant.dtype.names:
            return None
        pt, ct = instants_ns(plant), instants_ns(ctrl)
        x1, ok = np.interp(ct, pt, plant[col]), (ct >= pt[0]) & (ct <= pt[-1])
    else:
        # The reference at the controller's sample instants against the true position there.
        x1, ok = true_position_at_controller(plant, ctrl)
    xd = ctrl["x_d_m"]
    t = ctrl["t_s"]
    x1, xd, t = x1[ok], xd[ok], t[ok]
    stamp_s = instants_ns(ctrl)[ok] / 1e9
    e = xd - x1
    steady = t >= steady_from
    out = {"max_abs_error_m": float(np.max(np.abs(e))) if e.size else None,
           "steady_from_s": steady_from, "samples": int(e.size), "output": output}
    out.update(error_figures(np.abs(e[steady]), "steady_"))
    # What the rig does, beside what this machine let it do: outside the stall windows.
    stalls = stalls_of_both(plant, ctrl, period_s)
    calm = steady & outside_stalls(stamp_s, stalls)
    stalls = stalls[(stalls >= stamp_s[steady][0] - STALL_WINDOW_S)] if steady.any() else stalls[:0]
    out.update(error_figures(np.abs(e[calm]), "steady_stall_free_"))
    out["stall_window_s"] = STALL_WINDOW_S
    out["steady_stalls"] = int(stalls.size)
    out["steady_stall_free_fraction"] = float(calm.sum() / steady.sum()) if steady.sum() else None
    return out




def command(ctrl, steady_from):
    """The valve current the controller commanded, and when backstepping took over."""
    if ctrl is None or ctrl.size == 0:
        return None
    u = np.abs(ctrl["u_ma"])
    steady = ctrl["t_s"] >= steady_from
    bs = np.nonzero(ctrl["phase"] == PHASE["backstepping"])[0]
    return {"max_abs_ma": float(np.max(u)),
            "steady_max_abs_ma": float(np.max(u[steady])) if steady.any() else None,
            "steady_rms_ma": float(np.sqrt(np.mean(u[steady] ** 2))) if steady.any() else None,
            "backstepping_from_s": float(ctrl["t_s"][bs[0]]) if bs.size else None}
