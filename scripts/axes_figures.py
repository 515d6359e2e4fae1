"""The figures of a multi-axis run (plant.model = "multi_axis"): each actuator's length error
and the body's pose error per degree of freedom, steady state, for summary.json's "axes" and
the run's axes.png.

A leg's error is its law's reference for it at the controller's sample instant (law_ref_leg<i>)
against the leg's true length there (plant.csv's position_<leg>, interpolated between the
plant's samples); the pose's is the law's pose reference, its direction d (the law's d_x ..
d_yaw) times the rig's reference x_d (law_x_d), against the plant's true pose (pose_*)."""
import numpy as np

from run_figures import instants_ns, outside_stalls, stalls_of_both

POSE = ["x", "y", "z", "roll", "pitch", "yaw"]
POSE_UNITS = ["m", "m", "m", "rad", "rad", "rad"]


def legs_of(config):
    """The legs' names in plant order, from the run's signal table (position_<leg> sensors)."""
    legs = []
    for s in config.get("signals", []):
        n = s.get("name", "")
        if s.get("direction") == "sensor" and n.startswith("position_"):
            legs.append(n[len("position_"):])
    return legs


def free_dofs(config):
    kind = config.get("plant", {}).get("geometry", {}).get("kind", "stewart")
    return [2, 4] if kind == "beam" else list(range(6))


def column(plant, name):
    """plant.csv's column of a multi-axis output: its own name (the built-in plant), or
    fmu_<name> (the platform as an FMU); None if recorded under neither."""
    for c in (name, "fmu_" + name):
        if c in plant.dtype.names:
            return c
    return None


def leg_errors(plant, ctrl, config):
    """(leg, its length error at the controller's instants) for each leg the run records."""
    pt, ct = instants_ns(plant), instants_ns(ctrl)
    for i, leg in enumerate(legs_of(config)):
        ref, col = f"law_ref_leg{i + 1}", column(plant, f"position_{leg}")
        if ref in ctrl.dtype.names and col is not None:
            yield leg, ctrl[ref] - np.interp(ct, pt, plant[col])


def pose_errors(plant, ctrl, config):
    """(degree of freedom, its unit, the pose error at the controller's instants) for each free
    one the run records: the law's pose reference d x_d against the plant's pose."""
    if "law_x_d" not in ctrl.dtype.names:
        return
    pt, ct = instants_ns(plant), instants_ns(ctrl)
    law = config.get("controller", {}).get("law", "")
    keys = config.get("controller", {}).get(law, {})
    for d in free_dofs(config):
        name = POSE[d]
        col = column(plant, f"pose_{name}")
        if col is not None:
            ref = keys.get(f"d_{name}", 1.0 if name == "z" else 0.0) * ctrl["law_x_d"]
            yield name, POSE_UNITS[d], ref - np.interp(ct, pt, plant[col])


def axes(plant, ctrl, config, steady_from):
    """None unless the run is a multi-axis one (the built-in plant, or an FMU of one) whose law
    records its legs' references."""
    if plant is None or ctrl is None:
        return None
    legs = legs_of(config)
    if not legs or "law_ref_leg1" not in ctrl.dtype.names:
        return None
    pt, ct = instants_ns(plant), instants_ns(ctrl)
    ok = (ct >= pt[0]) & (ct <= pt[-1])
    steady = ok & (ctrl["t_s"] >= steady_from)
    # What the rig does outside this machine's stall windows (real time), as tracking's.
    period_s = config.get("experiment", {}).get("period_s", 1e-3)
    calm = steady & outside_stalls(ct / 1e9, stalls_of_both(plant, ctrl, period_s))
    out = {"legs": {}, "pose": {}, "steady_from_s": steady_from, "samples": int(steady.sum()),
           "stall_free_samples": int(calm.sum())}
    if not calm.any():  # a run shorter than its steady window's start
        return out
    for leg, e in leg_errors(plant, ctrl, config):
        out["legs"][leg] = {"steady_rms_error_m": float(np.sqrt(np.mean(e[steady] ** 2))),
                            "steady_max_abs_error_m": float(np.max(np.abs(e[steady]))),
                            "steady_stall_free_rms_error_m": float(np.sqrt(np.mean(e[calm] ** 2)))}
    if out["legs"]:
        worst = max(out["legs"], key=lambda k: out["legs"][k]["steady_rms_error_m"])
        out["worst_leg"] = worst
        out["worst_leg_steady_rms_error_m"] = out["legs"][worst]["steady_rms_error_m"]
        out["worst_leg_steady_stall_free_rms_error_m"] = max(
            v["steady_stall_free_rms_error_m"] for v in out["legs"].values())
    for name, unit, e in pose_errors(plant, ctrl, config):
        out["pose"][name] = {"unit": unit,
                             "steady_rms_error": float(np.sqrt(np.mean(e[steady] ** 2))),
                             "steady_max_abs_error": float(np.max(np.abs(e[steady]))),
                             "steady_stall_free_rms_error": float(np.sqrt(np.mean(e[calm] ** 2)))}
    return out


def plot(fig_path, plant, ctrl, config, steady_from):
    """axes.png: each leg's length error, and the pose error per degree of freedom."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t = ctrl["t_s"]
    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for leg, e in leg_errors(plant, ctrl, config):
        ax[0].plot(t, 1e3 * e, lw=0.7, label=leg)
    ax[0].set_ylabel("length error, mm")
    ax[0].legend(ncol=6, fontsize=8)
    a = axes(plant, ctrl, config, steady_from)
    law = config.get("controller", {}).get("law", "")
    for name, unit, e in pose_errors(plant, ctrl, config):
        ax[1].plot(t, 1e3 * e, lw=0.7, label=f"{name} [{'mm' if unit == 'm' else 'mrad'}]")
    ax[1].set_ylabel("pose error")
    ax[1].set_xlabel("t, s")
    ax[1].legend(ncol=6, fontsize=8)
    if a and a.get("worst_leg"):
        fig.suptitle(f"{law}: worst leg {a['worst_leg']} "
                     f"{1e3 * a['worst_leg_steady_rms_error_m']:.4f} mm rms (steady)")
    fig.tight_layout()
    fig.savefig(fig_path, dpi=110)
    plt.close(fig)
