#!/usr/bin/python3
"""HME before and after compensation against the sensing distance for one or more distance
sweeps (`xmrsim sweep SCENARIO --set scale.distance_mm=...`), beside the HME that Domajnko &
Krizaj measured on 24 AMR and 19 TMR sensors (Tables A1/A2, tools/data). A panel per sensor
type (labels starting with "TMR" on the TMR panel), a colour per sweep; points outside the
working range (status field_too_weak) are drawn hollow; after-compensation points only where
the model ran (ok).

usage: plot_distance.py OUT.png DATA_DIR LABEL=SWEEP.csv [LABEL=SWEEP.csv ...]
"""
import csv
import os
import sys

import xmr_csv  # tools/: sweep.csv by column name, units in brackets

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.lines import Line2D
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter


def paper(data_dir, name):
    rows = [r for r in csv.DictReader(line for line in open(os.path.join(data_dir, name))
                                      if not line.startswith("#"))]
    return ([float(r["hme_before_deg"]) for r in rows], [float(r["hme_after_deg"]) for r in rows])


def main(out, data_dir, *specs):
    if not specs:
        sys.exit(__doc__)
    # One panel per sensor type (a label starting with "TMR" goes to the TMR panel), each with
    # its own legend: a colour per sweep, and the three marker styles once.
    groups = {"AMR": [], "TMR": []}
    for spec in specs:
        label, _, path = spec.partition("=")
        groups["TMR" if label.startswith("TMR") else "AMR"].append((label, path))
    panels = [k for k in groups if groups[k]]
    fig, axes = plt.subplots(1, len(panels) + 1, figsize=(4.2 * len(panels) + 2.2, 5.2),
                             sharey=True,
                             gridspec_kw={"width_ratios": [4] * len(panels) + [1.6]})
    for a, kind in zip(axes, panels):
        for i, (label, path) in enumerate(groups[kind]):
            rows = xmr_csv.rows(path)
            key = list(rows[0].keys())[0]
            rows.sort(key=lambda r: float(r[key]))
            c = f"C{i % 10}"
            rated = [r for r in rows if r["hme_before"] not in ("", "nan")]
            inside = [r for r in rated if r["status"] != "field_too_weak"]
            weak = [r for r in rated if r["status"] == "field_too_weak"]
            ok = [r for r in rows if r["status"] == "ok"]
            a.plot([float(r[key]) for r in inside], [float(r["hme_before"]) for r in inside],
                   "o-", color=c, markersize=4, label=label)
            a.plot([float(r[key]) for r in ok], [float(r["hme_after"]) for r in ok], "s--",
                   color=c, alpha=0.7, markersize=3)
            if weak:
                a.plot([float(r[key]) for r in weak], [float(r["hme_before"]) for r in weak],
                       "o", mfc="none", color=c, markersize=4)
        style = [Line2D([], [], color="0.3", marker="o", ls="-", markersize=4,
                        label="before compensation"),
                 Line2D([], [], color="0.3", marker="s", ls="--", alpha=0.7, markersize=3,
                        label="after"),
                 Line2D([], [], color="0.3", marker="o", ls="none", mfc="none", markersize=4,
                        label="field too weak (flagged)")]
        handles, _ = a.get_legend_handles_labels()
        a.legend(handles=handles + style, fontsize=8, loc="upper left", framealpha=0.9)
        a.set_xlabel("sensing distance [mm]")
        a.set_title(f"simulated {kind}", fontsize=10)
        a.grid(True, which="major", alpha=0.3)
    a = axes[0]
    a.set_ylabel("HME [electrical deg]")
    a.set_yscale("log")
    a.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    a.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    a.yaxis.set_minor_formatter(NullFormatter())
    p = axes[-1]
    for x, (name, file) in enumerate((("AMR", "paper_table_a1_amr.csv"),
                                      ("TMR", "paper_table_a2_tmr.csv"))):
        before, after = paper(data_dir, file)
        p.plot([x - 0.15] * len(before), before, "o", color="k", alpha=0.6, markersize=4,
               label="before" if x == 0 else None)
        p.plot([x + 0.15] * len(after), after, "s", color="0.5", alpha=0.6, markersize=4,
               label="after" if x == 0 else None)
        p.vlines(x - 0.15, min(before), max(before), color="k", lw=0.8)
    p.set_xticks([0, 1], ["AMR\n(24)", "TMR\n(19)"])
    p.set_xlim(-0.6, 1.6)
    p.grid(True, which="major", axis="y", alpha=0.3)
    p.legend(fontsize=8, loc="upper right")
    p.set_title("measured\n(Domajnko & Krizaj 2018)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=120)


if __name__ == "__main__":
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    main(*sys.argv[1:])
