#!/usr/bin/python3
"""A production lot from `xmrsim sweep ... --sample`: compensation gain against HME before, one
dot per simulated sensor, with the measured samples of Domajnko & Krizaj (Sensors 18(7):2281,
2018, Tables A1 and A2) overlaid, and the gain's distribution beside the paper's.

usage: plot_lot.py SWEEP.csv REPORT.json PAPER_DIR OUT_DIR [FORMAT]   (png, svg or pdf)
"""
import csv
import json
import os
import statistics
import sys

import xmr_csv  # tools/: sweep.csv by column name, units in brackets

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def read_paper(path):
    """(hme_before_deg, gain) pairs of a table, skipping its '#' citation lines."""
    with open(path) as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    return [(float(r["hme_before_deg"]), float(r["relative_improvement"])) for r in rows]


def main(csv_path, report_path, paper_dir, out_dir, fmt="png"):
    rows = xmr_csv.rows(csv_path)
    report = json.load(open(report_path))
    amr = read_paper(os.path.join(paper_dir, "paper_table_a1_amr.csv"))
    tmr = read_paper(os.path.join(paper_dir, "paper_table_a2_tmr.csv"))
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.5), gridspec_kw={"width_ratios": [2, 1]})
    styles = {"ok": ("tab:blue", "o", "lot: compensated"),
              "not_compensated": ("tab:gray", "x", "lot: not compensable"),
              "field_too_weak": ("tab:red", "v", "lot: field too weak")}
    for status, (color, marker, label) in styles.items():
        sel = [r for r in rows if r["status"] == status]
        if sel:
            a.scatter([float(r["hme_before"]) for r in sel], [100 * float(r["gain"]) for r in sel],
                      s=14, c=color, marker=marker, alpha=0.6, label=f"{label} ({len(sel)})")
    a.scatter([h for h, _ in amr], [100 * g for _, g in amr], s=46, facecolors="none",
              edgecolors="k", marker="s", label=f"paper, AMR (Table A1, {len(amr)})")
    a.scatter([h for h, _ in tmr], [100 * g for _, g in tmr], s=46, facecolors="none",
              edgecolors="tab:green", marker="^", label=f"paper, TMR (Table A2, {len(tmr)})")
    a.set_xscale("log")
    a.set_xlabel("HME before compensation [electrical deg]")
    a.set_ylabel("gain: 1 - HME after / HME before [%]")
    a.set_ylim(-5, 100)
    a.grid(True, which="both", alpha=0.3)
    a.legend(fontsize=8, loc="lower right")
    g = report["gain"]
    hb = report["hme_before_deg"]
    a.set_title(f"lot of {report['points']}: HME before median {hb['median']:.3g} deg "
                f"(5-95%: {hb['p05']:.3g}-{hb['p95']:.3g})", fontsize=10)
    # The gain's distribution: the lot's (ok points) against the paper's samples.
    lot_gain = [100 * float(r["gain"]) for r in rows if r["status"] == "ok"]
    data = [lot_gain, [100 * x for _, x in amr], [100 * x for _, x in tmr]]
    names = ["lot", "paper AMR", "paper TMR"]
    b.boxplot(data, whis=(5, 95), showfliers=True)
    b.set_xticks([1, 2, 3], names)
    for i, d in enumerate(data):
        if d:
            b.annotate(f"median {statistics.median(d):.0f}%", (i + 1, 100), ha="center",
                       va="bottom", fontsize=8, annotation_clip=False)
    b.set_ylabel("gain [%]")
    b.set_ylim(-5, 108)
    b.grid(True, axis="y", alpha=0.3)
    b.set_title(f"gain (whiskers 5-95%); lot median {100 * g['median']:.1f}%", fontsize=10)
    fig.suptitle("Lagging-domain compensation over a production lot, beside the paper's "
                 "measured sensors (Domajnko & Krizaj 2018)", fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, f"lot_gain_vs_hme.{fmt}"), dpi=110)


if __name__ == "__main__":
    if len(sys.argv) not in (5, 6):
        sys.exit(__doc__)
    main(*sys.argv[1:])
