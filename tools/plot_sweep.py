#!/usr/bin/python3
"""HME before and after compensation against the first swept key of an `xmrsim sweep`, one
pair of curves per value of a second swept key (when there is one).

usage: plot_sweep.py SWEEP.csv OUT_DIR [FORMAT]   (FORMAT: png, svg or pdf)
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.ticker import FuncFormatter, LogLocator, MaxNLocator, NullFormatter

UNITS = {"_mm": "mm", "_um": "um", "_mT": "mT", "_deg": "deg", "_kA_per_m": "kA/m",
         "_A_per_m": "A/m", "_Hz": "Hz", "_V": "V", "_m_per_s": "m/s", "_ns": "ns", "_T": "T"}


def axis_label(key):
    """'scale.distance_mm' -> 'distance [mm] (scale.distance_mm)'."""
    leaf = key.rsplit(".", 1)[-1]
    for suffix, unit in sorted(UNITS.items(), key=lambda kv: -len(kv[0])):
        if leaf.endswith(suffix):
            return f"{leaf[: -len(suffix)].replace('_', ' ')} [{unit}] ({key})"
    return f"{leaf.replace('_', ' ')} ({key})"


def main(csv_path, out_dir, fmt="png"):
    rows = list(csv.DictReader(open(csv_path)))
    if not rows:
        sys.exit(f"{csv_path}: no rows")
    columns = list(rows[0].keys())
    keys = columns[: columns.index("hme_before")]
    key, second = keys[0], (keys[1] if len(keys) > 1 else None)
    groups = sorted({r[second] for r in rows}, key=float) if second else [None]
    fig, a = plt.subplots(figsize=(7.5, 4.5))
    for gi, g in enumerate(groups):
        sel = sorted((r for r in rows if second is None or r[second] == g), key=lambda r: float(r[key]))
        ok = [r for r in sel if r["status"] == "ok"]
        rated = [r for r in sel if r["hme_before"] not in ("", "nan")]
        tag = "" if second is None else f", {second.rsplit('.', 1)[-1]} = {float(g):g}"
        colour = f"C{gi % 10}"
        a.plot([float(r[key]) for r in rated], [float(r["hme_before"]) for r in rated], "o-",
               color=colour, label="before" + tag)
        a.plot([float(r[key]) for r in ok], [float(r["hme_after"]) for r in ok], "s--",
               color=colour, label="after" + tag, alpha=0.8)
    refused = [r for r in rows if r["status"] == "not_compensated"]
    weak = [r for r in rows if r["status"] == "field_too_weak"]
    if refused:  # the calibration refused its model: the output was left as it was
        a.plot([float(r[key]) for r in refused], [float(r["hme_before"]) for r in refused], "x",
               color="red", markersize=10, label="not compensated (identity)")
    if weak:  # outside the working range: the readings' vector length collapsed
        xs = sorted({float(r[key]) for r in rows})
        half = 0.5 * (xs[1] - xs[0]) if len(xs) > 1 else 0.0
        a.axvspan(min(float(r[key]) for r in weak) - half, max(float(r[key]) for r in weak),
                  color="0.85", zorder=0, label="field too weak (outside the working range)")
    a.set_xlabel(axis_label(key))
    a.set_ylabel("HME [electrical deg]")
    a.set_yscale("log")
    # Labelled ticks at 1, 2, 5 of every decade: a sweep rarely spans more than two.
    a.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    a.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    a.yaxis.set_minor_formatter(NullFormatter())
    a.xaxis.set_major_locator(MaxNLocator(nbins=8))
    a.grid(True, which="major", alpha=0.3)
    a.legend(fontsize=8)
    ok_all = [r for r in rows if r["status"] == "ok"]
    title = f"{len(ok_all)} of {len(rows)} points compensated, {len(refused)} refused"
    if weak:
        title += f", {len(weak)} outside the working range"
    a.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(f"{out_dir}/hme_vs_{key.replace('.', '_')}.{fmt}", dpi=120)


if __name__ == "__main__":
    if len(sys.argv) not in (3, 4) or (len(sys.argv) == 4 and sys.argv[3] not in ("png", "svg", "pdf")):
        sys.exit(__doc__)
    main(*sys.argv[1:])
