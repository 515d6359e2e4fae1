#!/usr/bin/python3
"""A sweep's results: cases.csv, report.md and the plots."""
import csv
import json
import math
import os
from sweep_plan import SweepError, ROOT  # noqa: E402


def fmt(v):
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.9g}"
    if isinstance(v, list):
        return " ".join(fmt(x) for x in v)
    return str(v)


def column(key, kinds):
    """A varied key's column name: factors are times the experiment's own value."""
    return f"{key} (x nominal)" if kinds.get(key) == "factors" else key


def write_cases_csv(folder, keys, kinds, figures, results):
    with open(os.path.join(folder, "cases.csv"), "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["case", "status"] + [column(k, kinds) for k in keys] + figures)
        for r in results:
            w.writerow([r["case"], r["status"]] + [fmt(r["params"][k]) for k in keys] +
                       [fmt(r["figures"].get(k)) for k in figures])
    with open(os.path.join(folder, "failed.txt"), "w") as f:
        for r in results:
            if r["status"] != "ok":
                f.write(f"case {r['case']:04d} {r['status']}: "
                        f"{json.dumps(r['params'])}: {r['why']}\n")


def unit(key):
    """Display scale and unit of a figure, from its name."""
    leaf = key.split(".")[-1]
    if "rel_error" in key or leaf.startswith("theta"):
        return 100.0, "%"
    if leaf.endswith("_m"):
        return 1e3, "mm"
    if leaf.endswith("_ma"):
        return 1.0, "mA"
    if leaf.endswith("_s"):
        return 1.0, "s"
    return 1.0, ""


def label(key):
    s, u = unit(key)
    return f"{key} ({u})" if u else key


def stats(vals):
    n = len(vals)
    mean = sum(vals) / n
    sd = math.sqrt(sum((v - mean) ** 2 for v in vals) / (n - 1)) if n > 1 else 0.0
    return mean, sd, min(vals), max(vals), n


def write_report(folder, sw, keys, kinds, figures, results, path=None):
    group_by = sw.get("group_by", [k for k in keys if k != "experiment.seed"])
    for g in group_by:
        if g not in keys:
            raise SweepError(f"{sw['_path']}: key 'sweep.group_by': '{g}' is not a varied key")
    ok = [r for r in results if r["status"] == "ok"]
    groups = {}
    for r in ok:
        groups.setdefault(tuple(fmt(r["params"][g]) for g in group_by), []).append(r)
    lines = [f"# Sweep `{sw['name']}`", ""]
    if sw.get("description"):
        lines += [sw["description"], ""]
    lines += [f"Sweep file `{os.path.relpath(sw['_path'], ROOT)}`: {len(results)} cases "
             f"({len(ok)} ok, {len(results) - len(ok)} failed or diverged), lock-step."]
    over = [k for k in keys if k not in group_by]
    if over:
        lines.append(f"Mean ± sd (min..max) over {', '.join(over)}, per "
                     f"{', '.join(group_by) if group_by else 'sweep'}.")
    lines.append("")
    if all(len(v) == 1 for v in groups.values()) and not over:
        lines.append("| " + " | ".join([column(g, kinds) for g in group_by] + [label(f) for f in figures]) + " |")
        lines.append("|" + "---|" * (len(group_by) + len(figures)))
        for gk, rs in groups.items():
            cells = []
            for f in figures:
                s, _ = unit(f)
                v = rs[0]["figures"].get(f)
                cells.append("" if v is None else f"{v * s:.4g}")
            lines.append("| " + " | ".join(list(gk) + cells) + " |")
    else:
        for gk, rs in groups.items():
            if group_by:
                lines.append("### " + ", ".join(f"{column(g, kinds)} = {v}" for g, v in zip(group_by, gk)))
                lines.append("")
            lines.append("| figure | mean | sd | min | max | n |")
            lines.append("|---|---|---|---|---|---|")
            for f in figures:
                vals = [r["figures"][f] for r in rs if r["figures"].get(f) is not None]
                if not vals:
                    continue
                s, _ = unit(f)
                m, sd, lo, hi, n = stats([v * s for v in vals])
                lines.append(f"| {label(f)} | {m:.4g} | {sd:.3g} | {lo:.4g} | {hi:.4g} | {n} |")
            lines.append("")
    failed = [r for r in results if r["status"] != "ok"]
    if failed:
        lines += ["", "Failed or diverged:", ""]
        lines += [f"- case {r['case']:04d} {r['status']} {json.dumps(r['params'])}: {r['why']}"
                  for r in failed]
    text = "\n".join(lines).rstrip() + "\n"
    with open(os.path.join(folder, "report.md"), "w") as f:
        f.write(text)
    if path:
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        with open(path, "w") as f:
            f.write(text)


def write_plots(folder, keys, kinds, figures, results):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    pdir = os.path.join(folder, "plots")
    os.makedirs(pdir, exist_ok=True)
    ok = [r for r in results if r["status"] == "ok"]
    for k in keys:
        xs_raw = [r["params"][k] for r in ok]
        numeric = all(isinstance(x, (int, float)) for x in xs_raw)
        cats = sorted({fmt(x) for x in xs_raw}) if not numeric else None
        for f in figures:
            pts = [(x, r["figures"].get(f)) for x, r in zip(xs_raw, ok) if r["figures"].get(f) is not None]
            if not pts:
                continue
            s, _ = unit(f)
            fig, ax = plt.subplots(figsize=(6, 4))
            xs = [x if numeric else cats.index(fmt(x)) for x, _ in pts]
            ax.plot(xs, [v * s for _, v in pts], "o", alpha=0.7)
            if not numeric:
                ax.set_xticks(range(len(cats)), cats, rotation=15)
            ax.set_xlabel(column(k, kinds))
            ax.set_ylabel(label(f))
            ax.grid(True, alpha=0.3)
            fig.tight_layout()
            fig.savefig(os.path.join(pdir, f"{f.replace('.', '_')}_vs_{k.replace('.', '_')}.png"), dpi=90)
            plt.close(fig)


# ---- main ----------------------------------------------------------------------------------
