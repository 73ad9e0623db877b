#!/usr/bin/python3
"""HME before and after compensation, and the gain, against the first swept key of an
`xmrsim sweep`: one pair of curves per value of a second swept key (when there is one), or, for a
lot (keys sampled with --sample), the median and the 10-90% band of the samples at each grid
point. Points outside the working range (field_too_weak) and points that ended in an error are
marked along the axis and counted in the title, never plotted at their values or dropped.

usage: plot_sweep.py SWEEP.csv [SCENARIO.yaml] OUT_DIR [FORMAT]
  SCENARIO.yaml: the sweep's resolved scenario (sweep_scenario.yaml), for the scenario's name and
  the sampled keys; FORMAT: png (default), svg or pdf.
"""
import re
import statistics
import sys

import xmr_csv  # tools/: sweep.csv by column name, units in brackets

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.ticker import FuncFormatter, LogLocator, MaxNLocator, NullFormatter

UNITS = {"_mm": "mm", "_um": "um", "_mT": "mT", "_deg": "deg", "_kA_per_m": "kA/m",
         "_A_per_m": "A/m", "_Hz": "Hz", "_V": "V", "_m_per_s": "m/s", "_ns": "ns", "_T": "T"}
MAX_LEGEND_GROUPS = 6  # beyond this many values of the second key: a colour bar, no legend


def axis_label(key):
    """'scale.distance_mm' -> 'distance [mm] (scale.distance_mm)'."""
    leaf = key.rsplit(".", 1)[-1]
    for suffix, unit in sorted(UNITS.items(), key=lambda kv: -len(kv[0])):
        if leaf.endswith(suffix):
            return f"{leaf[: -len(suffix)].replace('_', ' ')} [{unit}] ({key})"
    return f"{leaf.replace('_', ' ')} ({key})"


def scenario_info(path):
    """The scenario's name and the keys the sweep sampled, from sweep_scenario.yaml."""
    name, sampled = None, set()
    if not path:
        return name, sampled
    with open(path) as f:
        for line in f:
            if line.startswith("#"):
                sampled |= set(re.findall(r"--sample ([^=\s]+)=", line))
            m = re.match(r"name:\s*(.+?)\s*$", line)
            if m and name is None:
                name = m.group(1).strip("'\"")
    return name, sampled


def quantiles(values):
    """Median and the 10% and 90% quantiles (linear between order statistics)."""
    v = sorted(values)
    if len(v) == 1:
        return v[0], v[0], v[0]
    q = statistics.quantiles(v, n=10, method="inclusive")
    return statistics.median(v), q[0], q[-1]


def number(r, column):
    v = r.get(column, "")
    return float(v) if v not in ("", "nan") else float("nan")


def main(csv_path, scenario_path, out_dir, fmt="png"):
    rows = xmr_csv.rows(csv_path)
    if not rows:
        sys.exit(f"{csv_path}: no rows")
    name, sampled = scenario_info(scenario_path)
    columns = list(rows[0].keys())
    grid = [k for k in columns[: columns.index("hme_before")] if k not in sampled]
    if not grid:
        sys.exit(f"{csv_path}: no swept grid key")
    key, second = grid[0], (grid[1] if len(grid) > 1 else None)
    lot = bool(sampled)
    ok = [r for r in rows if r["status"] == "ok"]
    refused = [r for r in rows if r["status"] == "not_compensated"]
    weak = [r for r in rows if r["status"] == "field_too_weak"]
    errors = [r for r in rows if r["status"].startswith("error")]
    rated = ok + refused  # inside the working range, rated

    fig, (a, g) = plt.subplots(2, 1, figsize=(7.5, 6.0), sharex=True,
                               gridspec_kw={"height_ratios": [3, 2]})
    groups = sorted({r[second] for r in rows}, key=float) if second else [None]
    many = len(groups) > MAX_LEGEND_GROUPS
    cmap = plt.get_cmap("viridis")
    for gi, gv in enumerate(groups):
        sel = [r for r in rated if second is None or r[second] == gv]
        if not sel:
            continue
        colour = cmap(gi / max(1, len(groups) - 1)) if many else f"C{gi % 10}"
        tag = "" if second is None or many else f", {second.rsplit('.', 1)[-1]} = {float(gv):g}"
        xs = sorted({float(r[key]) for r in sel})
        for column, style, label, axis, scale in (("hme_before", "o-", "before", a, 1.0),
                                                  ("hme_after", "s--", "after", a, 1.0),
                                                  ("gain", "o-", "gain", g, 100.0)):
            at = {x: [scale * number(r, column) for r in sel if float(r[key]) == x] for x in xs}
            if lot:
                med, lo, hi = zip(*(quantiles(at[x]) for x in xs))
                axis.fill_between(xs, lo, hi, color=colour, alpha=0.15, linewidth=0)
                ys = med
                label += " (median, 10-90%)"
            else:
                ys = [at[x][0] for x in xs]
            axis.plot(xs, ys, style, color=colour, markersize=4, alpha=0.9 if column != "hme_after" else 0.8,
                      label=None if many or axis is g else label + tag)
    if refused:  # the calibration refused its model: the output was left as it was
        a.plot([float(r[key]) for r in refused], [float(r["hme_before"]) for r in refused], "x",
               color="red", markersize=9, label="not compensated (identity)")
    # Along the axis, not at their values: points outside the working range and errors.
    edge = a.get_xaxis_transform()  # x in data, y in axes fraction
    if weak:
        a.plot([float(r[key]) for r in weak], [0.03] * len(weak), "v", color="0.45",
               transform=edge, clip_on=False, label="field too weak (outside the working range)")
        g.plot([float(r[key]) for r in weak], [0.05] * len(weak), "v", color="0.45",
               transform=g.get_xaxis_transform(), clip_on=False)
    if errors:
        a.plot([float(r[key]) for r in errors], [0.97] * len(errors), "X", color="crimson",
               markersize=9, transform=edge, clip_on=False, label="error (see sweep.csv)")
    a.set_ylabel("HME [electrical deg]")
    a.set_yscale("log")
    # Labelled ticks at 1, 2, 5 of every decade: a sweep rarely spans more than two.
    a.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    a.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    a.yaxis.set_minor_formatter(NullFormatter())
    a.grid(True, which="major", alpha=0.3)
    g.set_ylabel("gain [%]")
    g.set_ylim(min(0.0, *(100 * number(r, "gain") for r in rated)) if rated else 0.0, 100.0)
    g.grid(True, alpha=0.3)
    g.set_xlabel(axis_label(key))
    g.xaxis.set_major_locator(MaxNLocator(nbins=8))
    xs_all = [float(r[key]) for r in rows]
    pad = 0.03 * (max(xs_all) - min(xs_all) or 1.0)
    g.set_xlim(min(xs_all) - pad, max(xs_all) + pad)
    handles, labels = a.get_legend_handles_labels()
    if handles:
        a.legend(fontsize=8, loc="best")
    if many:
        sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(float(groups[0]), float(groups[-1])))
        fig.colorbar(sm, ax=[a, g], label=axis_label(second))
    title = (f"{name}: " if name else "") + f"{len(ok)} of {len(rows)} points compensated"
    title += f", {len(refused)} refused"
    if weak:
        title += f", {len(weak)} outside the working range"
    if errors:
        title += f", {len(errors)} errors"
    if lot:
        title += f"\nlot: {', '.join(sorted(sampled))} sampled"
    a.set_title(title, fontsize=10)
    if not many:
        fig.tight_layout()
    fig.savefig(f"{out_dir}/hme_vs_{key.replace('.', '_')}.{fmt}", dpi=120)
    return fig


if __name__ == "__main__":
    FORMATS = ("png", "svg", "pdf")
    a = sys.argv[1:]
    if len(a) == 2:
        main(a[0], None, a[1])
    elif len(a) == 3 and a[2] in FORMATS:
        main(a[0], None, a[1], a[2])
    elif len(a) == 3:
        main(a[0], a[1], a[2])
    elif len(a) == 4 and a[3] in FORMATS:
        main(*a)
    else:
        sys.exit(__doc__)
