#!/usr/bin/python3
"""Merges a run folder's plant and controller outputs into summary.json, events.log, config.toml.

The tracking error is e = x_d - x1 with x1 the plant's TRUE position (plant.csv), x_d the
controller's reference (controller.csv), at the same physical time: the plant's samples are
interpolated to the controller's sample instants (instant_ns: CLOCK_MONOTONIC in real time, the
plant's sample clock in lock-step). Steady-state figures: RMS, the
99th percentile of |e| and the maximum, from --steady-from on.

A process that crashed leaves no <role>_summary.json: the summary is then written from what
exists (its CSV and log) with "complete": false, how each process ended (--plant-exit,
--controller-exit: an exit code, or 128 + n for signal n as the shell reports it) and the time
of the crash; the exit status is then 1.

usage: summarize.py RUN_DIR [--steady-from S] [--plant-exit N] [--controller-exit N]
"""
import argparse
import json
import os
import shutil
import sys
import tomllib

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from rig_names import THETA  # noqa: E402
# What a run folder's files say, read and reduced (run_figures.py); named here too, as the
# scripts and tests that import summarize use them.
from run_figures import (STALL_WINDOW_S, command, ended, instants_ns, load_csv,  # noqa: E402,F401
                         load_json, outside_stalls, stalls_of_both, tracking,
                         true_position_at_controller)
from axes_figures import axes  # noqa: E402

ROLES = ("plant", "controller")


def merge_logs(run):
    lines = []
    for role in ROLES:
        path = os.path.join(run, role + ".log")
        if os.path.exists(path):
            with open(path) as f:
                lines += [l.rstrip("\n") for l in f if l.strip()]
    lines.sort(key=lambda l: l[:26])
    with open(os.path.join(run, "events.log"), "w") as f:
        f.write("\n".join(lines) + "\n")
    return lines


def safe_events_from_log(run, role):
    """Safe-state transitions as the process logged them (all that is left after a crash)."""
    path = os.path.join(run, role + ".log")
    if not os.path.exists(path):
        return []
    keys = ("safe state", "output 0 mA", "valve centred")
    with open(path) as f:
        return [l.rstrip("\n") for l in f if any(k in l for k in keys)]


def first_error(run, role):
    """The first error a process logged (its own reason for ending), without the log's stamp."""
    path = os.path.join(run, role + ".log")
    if not os.path.exists(path):
        return None
    with open(path) as f:
        for l in f:
            if "] error: " in l:
                return l.split("] error: ", 1)[1].rstrip("\n")
    return None


def how_it_ended(role, c):
    """One process's ending in words: its exit, when, and its own error line."""
    e = c["ended"] or {}
    text = f"{role} " + (f"killed by {e['signal']}" if "signal" in e else f"exited {e.get('exit_code')}")
    t = c["last_sample_t_s"]
    text += f" at t = {t:.3f} s" if t is not None else " before its first sample"
    if c.get("error"):
        text += f" ({c['error']})"
    return text


def change_owner(set_text):
    """The process whose application time a live change is scheduled at in a repeat: the plant
    for the load and the valve current's ADC, the controller for the rest."""
    key = set_text.split("=", 1)[0].strip()
    return "plant" if key == "load" or key.startswith(("load.", "wire.command.")) else "controller"


def merge_changes(side):
    """Every scheduled and live change, with when each process applied it."""
    out = []
    for source in ("schedule", "console"):
        seen = {}
        for role in ROLES:
            if not side[role]:
                continue
            count = {}
            for c in side[role].get("changes", []):
                if c["source"] != source:
                    continue
                n = count[c["set"]] = count.get(c["set"], 0) + 1  # the n-th time this text came
                key = (c["set"], n)
                if key not in seen:
                    seen[key] = {"source": source, "set": c["set"], "time_s": c.get("time_s"),
                                 "applied_s": {}}
                    out.append(seen[key])
                seen[key]["applied_s"][role] = c["applied_s"]
    for c in out:
        if c["source"] == "console":
            at = c["applied_s"]
            c["time_s"] = at.get(change_owner(c["set"])) or next((v for v in at.values() if v is not None), None)
    return out


def schedule_live_changes(run, changes):
    """Appends the live changes to RUN/config.toml as [[schedule]] entries, so that running it
    repeats the run with them."""
    live = [c for c in changes if c["source"] == "console" and c["time_s"] is not None]
    if not live:
        return
    with open(os.path.join(run, "config.toml"), "a") as f:
        f.write("\n# Live changes of this run (console), applied at these times\n")
        for c in live:
            f.write(f"\n[[schedule]]\ntime_s = {c['time_s']!r}\nset = {json.dumps(c['set'])}\n")


def theta_from(ps, cs, plant, ctrl):
    true = ps["theta_true"] if ps else (
        {k: float(plant[k][-1]) for k in THETA} if plant is not None else None)
    est = cs["theta_estimate"] if cs else (
        {k: float(ctrl[k][-1]) for k in THETA} if ctrl is not None else None)
    if true and any(true.get(k) is None or true[k] != true[k] for k in THETA):
        true = None  # a plant without a theta (an FMU that does not declare one): no errors
    return true, est


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("run")
    ap.add_argument("--steady-from", type=float, help="start of the steady-state window, s "
                    "(default: the experiment's steady_from_s)")
    ap.add_argument("--plant-exit", type=int)
    ap.add_argument("--controller-exit", type=int)
    ap.add_argument("--experiment-file", help="the experiment file the run was started with: its "
                    "name and mode stand in when neither process resolved the configuration")
    ap.add_argument("--lockstep", action="store_true", help="the run was asked for in lock-step")
    a = ap.parse_args()
    asked = asked_for(a.experiment_file, a.lockstep)
    summary, line = summarize_run(a.run, a.steady_from, a.plant_exit, a.controller_exit, asked)
    print(line)
    return 0 if summary["complete"] else 1


def asked_for(experiment_file, lockstep):
    """The experiment's name and mode as the launcher asked for them, for a run refused before
    either process resolved its configuration: the file's own (when it parses), --lockstep
    winning over its mode, else the file's name."""
    if experiment_file is None:
        return {"mode": "lockstep"} if lockstep else {}
    experiment = {}
    try:
        with open(experiment_file, "rb") as f:
            experiment = tomllib.load(f).get("experiment", {})
    except (OSError, tomllib.TOMLDecodeError):
        pass
    name = experiment.get("name") if isinstance(experiment.get("name"), str) else None
    mode = experiment.get("mode") if isinstance(experiment.get("mode"), str) else "realtime"
    return {"name": name or os.path.splitext(os.path.basename(experiment_file))[0],
            "mode": "lockstep" if lockstep else mode}


def summarize_run(run, steady_from=None, plant_exit=None, controller_exit=None, asked=None,
                  records=None):
    """Writes RUN/summary.json and events.log; returns the summary and its one-line digest.
    asked: the name and mode the launcher asked for (asked_for), used where no process resolved
    the configuration. records: each role's record as load_csv gives it (a sweep's workers
    hand it over in memory), instead of reading RUN's files."""
    asked = asked or {}
    side = {r: load_json(os.path.join(run, r + "_summary.json")) for r in ROLES}
    csv = ({r: records.get(r) for r in ROLES} if records is not None else
           {r: load_csv(os.path.join(run, r + ".csv")) for r in ROLES})
    ps, cs = side["plant"], side["controller"]
    plant, ctrl = csv["plant"], csv["controller"]
    exits = {"plant": plant_exit, "controller": controller_exit}
    for r in ROLES:
        if exits[r] is None and side[r]:
            exits[r] = side[r]["exit_code"]
    complete = all(side[r] is not None for r in ROLES) and all(exits[r] == 0 for r in ROLES)
    # The resolved configuration either process wrote (each writes it before it starts): the
    # controller's first, which resolved its law's keys too (a path key to where it was found).
    config = {}
    for name in ("config.controller.toml", "config.plant.toml"):
        if os.path.exists(os.path.join(run, name)):
            shutil.copyfile(os.path.join(run, name), os.path.join(run, "config.toml"))
            with open(os.path.join(run, name), "rb") as f:
                config = tomllib.load(f)
            break
    experiment = config.get("experiment", {})
    if steady_from is None:
        steady_from = experiment.get("steady_from_s", 4.0)
    mode = experiment.get("mode", asked.get("mode", "realtime"))
    controller_cfg = config.get("controller", {})
    ctrl_mode = controller_cfg.get("law", controller_cfg.get("mode"))  # or its older spelling

    true, est = theta_from(ps, cs, plant, ctrl)
    rel = {k: (est[k] / true[k] - 1.0) for k in THETA} if true and est else None
    ratios = None
    if true and est:
        ratios = {
            "theta31_over_theta33_rel_error": (est["theta31"] / est["theta33"]) / (true["theta31"] / true["theta33"]) - 1.0,
            "theta32_over_theta33_rel_error": (est["theta32"] / est["theta33"]) / (true["theta32"] / true["theta33"]) - 1.0,
        }
    summary = {
        "experiment": experiment.get("name", asked.get("name", os.path.basename(os.path.normpath(run)))),
        "mode": mode,
        "controller_mode": ctrl_mode,
        "seed": experiment.get("seed"),
        "complete": complete,
        "duration_s": ps["duration_s"] if ps else (float(plant["t_s"][-1]) if plant is not None else None),
        "exit_codes": {r: exits[r] for r in ROLES},
        "ended": {r: ended(exits[r]) for r in ROLES},
        "theta_true": true,
        "theta_estimate": est,
        "theta_rel_error": rel,
        "theta_ratios": ratios,
        "identification": cs["identification"] if cs else None,
        "identification_axes": cs.get("identification_axes") if cs else None,
        "tracking": tracking(plant, ctrl, mode, steady_from, experiment.get("period_s", 1e-3),
                             ((cs or {}).get("tracks") or {}).get("output", "position"), config)
        if ctrl_mode != "identify" else None,
        "command": command(ctrl, steady_from),
        "axes": axes(plant, ctrl, config, steady_from),
        "timing": {r: side[r]["timing"] if side[r] else None for r in ROLES},
        "realtime": {r: side[r]["realtime"] if side[r] else None for r in ROLES},
        "validity": ps.get("validity") if ps else None,
        "fmu": ps.get("fmu") if ps else None,
        "safe_state_events": {r: side[r]["safe_state_events"] if side[r] else len(safe_events_from_log(run, r))
                              for r in ROLES},
        "telemetry": {r: side[r]["telemetry"] if side[r] else None for r in ROLES},
        # Why a run that reached its end is not a good one: a diverged plant, a faulted law.
        "ending": {r: side[r]["ending"] for r in ROLES if side[r] and side[r].get("ending")} or None,
    }
    if ps and cs:
        summary["wire"] = {
            "frames_written": ps["wire"]["frames_written"] + cs["wire"]["frames_written"],
            "lost": ps["wire"]["lost_frames"] + cs["wire"]["lost_frames"],
            "stale_reads": ps["wire"]["stale_reads"] + cs["wire"]["stale_reads"],
            "errors": ps["wire"]["errors"] + cs["wire"]["errors"],
            "plant_side": ps["wire"],
            "controller_side": cs["wire"],
        }
    else:
        summary["wire"] = {f"{r}_side": side[r]["wire"] for r in ROLES if side[r]}
    summary["stalls"] = {r: side[r]["timing"]["stalls"] if side[r] else None for r in ROLES}
    # End to end: plant sample -> controller read -> command on the wire -> plant read.
    if plant is not None and "loop_latency_us" in plant.dtype.names:
        lat = plant["loop_latency_us"][np.isfinite(plant["loop_latency_us"])]
        if lat.size:
            summary["loop_latency_us"] = {"p50": float(np.percentile(lat, 50)),
                                          "p99": float(np.percentile(lat, 99)),
                                          "max": float(np.max(lat)), "samples": int(lat.size)}
    if not complete:
        crashed = [r for r in ROLES if exits[r] not in (0, None) or side[r] is None]
        summary["crash"] = {
            r: {"ended": ended(exits[r]), "summary_written": side[r] is not None,
                "last_sample_t_s": float(csv[r]["t_s"][-1]) if csv[r] is not None else None,
                "last_sample_stamp_ns": int(csv[r]["stamp_ns"][-1]) if csv[r] is not None else None,
                "error": first_error(run, r)}
            for r in crashed}
        summary["safe_state_log"] = {r: safe_events_from_log(run, r) for r in ROLES}
    # Over DDS: what each side's bridge counted, and the network latency of what it received.
    if any(side[r] and "dds" in side[r] for r in ROLES):
        summary["dds"] = {r: side[r].get("dds") if side[r] else None for r in ROLES}
        summary["network_latency_us"] = {r: side[r]["dds"]["network_latency_us"]
                                         for r in ROLES if side[r] and "dds" in side[r]}
    summary["changes"] = merge_changes(side)
    if config:
        schedule_live_changes(run, summary["changes"])
    merge_logs(run)
    with open(os.path.join(run, "summary.json"), "w") as f:
        json.dump(summary, f, indent=2)
    t = summary["tracking"]
    # Without a resolved configuration (refused before either process wrote it) the mode is not
    # known: say so rather than print a default.
    line = (f"{summary['experiment']} ({summary['mode']}, {ctrl_mode})" if ctrl_mode is not None
            else f"{summary['experiment']} ({summary['mode']}; configuration not resolved)")
    if t:
        if t.get("output", "position") == "position":
            mm = lambda v, d: "n/a" if v is None else f"{v * 1e3:.{d}f} mm"  # noqa: E731
        else:  # a law's own output, in its signal's unit
            unit = next((s.get("unit", "") for s in config.get("signals", [])
                         if s.get("name") == t["output"]), "")
            mm = lambda v, d: "n/a" if v is None else f"{v:.4g} {unit} of {t['output']}"  # noqa: E731
        line += (f": max |e| {mm(t['max_abs_error_m'], 3)}, steady rms {mm(t['steady_rms_error_m'], 4)}, "
                 f"p99 {mm(t['steady_p99_abs_error_m'], 4)}, max {mm(t['steady_max_abs_error_m'], 4)}")
        if mode == "realtime":
            frac = t["steady_stall_free_fraction"]
            line += (f"; outside stalls ({0 if frac is None else frac * 100:.0f} % of the steady window): "
                     f"rms {mm(t['steady_stall_free_rms_error_m'], 4)}, "
                     f"max {mm(t['steady_stall_free_max_abs_error_m'], 4)}")
    elif rel:
        line += ": theta rel. error " + " ".join(f"{k[5:]}:{v*100:+.2f}%" for k, v in rel.items())
    if "loop_latency_us" in summary:
        ll = summary["loop_latency_us"]
        line += f"; loop latency p50 {ll['p50']:.0f} us, p99 {ll['p99']:.0f} us, max {ll['max']:.0f} us"
    if "network_latency_us" in summary:
        line += "; network latency p50/p99/max " + ", ".join(
            f"{r} {v['p50']:.0f}/{v['p99']:.0f}/{v['max']:.0f} us" for r, v in summary["network_latency_us"].items())
    st = summary["stalls"]
    if mode == "realtime" and all(v is not None for v in st.values()):
        line += f"; stalls plant {st['plant']}, controller {st['controller']}"
    if not complete:
        line += "; INCOMPLETE: " + "; ".join(how_it_ended(r, c) for r, c in summary["crash"].items())
    return summary, line


if __name__ == "__main__":
    sys.exit(main())
