#!/usr/bin/python3
"""Gain of distance-scheduled compensation against the swept key of an `xmrsim sweep` of a
scenario with compensator.schedule (its sweep.csv has gain_nominal and gain_scheduled): the
model calibrated at each point's own distance (in situ), the nominal model (calibrated once at
compensator.schedule.nominal_mm), and the schedule; the type calibration's distances marked.
HME before compensation on a second axis. Prints the same numbers as a Markdown table (the one
docs/compensator.md shows).

usage: plot_schedule.py SWEEP.csv SWEEP_SCENARIO.yaml OUT_DIR [FORMAT]   (png, svg or pdf)
"""
import sys

import xmr_csv  # tools/: sweep.csv by column name, units in brackets

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter


def schedule_keys(yaml_path):
    """compensator.schedule.{sets,from_mm,to_mm,nominal_mm} from the resolved scenario (flat
    'key: value' lines under 'compensator:' / '  schedule:', as `sweep` writes it)."""
    keys, section = {}, []
    for line in open(yaml_path):
        text = line.split("#", 1)[0].rstrip()
        if not text.strip():
            continue
        depth = (len(text) - len(text.lstrip())) // 2
        name, _, value = text.strip().partition(":")
        section = section[:depth] + [name]
        if value.strip():
            keys[".".join(section)] = value.strip().strip("'")
    return keys


def main(csv_path, yaml_path, out_dir, fmt="png"):
    rows = xmr_csv.rows(csv_path)
    if not rows or "gain_scheduled" not in rows[0]:
        sys.exit(f"{csv_path}: expected a sweep with columns gain_nominal and gain_scheduled "
                 "(a scenario with compensator.schedule)")
    key = list(rows[0].keys())[0]
    rows = sorted((r for r in rows if r["status"] in ("ok", "not_compensated")),
                  key=lambda r: float(r[key]))
    x = [float(r[key]) for r in rows]
    k = schedule_keys(yaml_path)
    sets = int(float(k.get("compensator.schedule.sets", "0")))
    lo = float(k.get("compensator.schedule.from_mm", "nan"))
    hi = float(k.get("compensator.schedule.to_mm", "nan"))
    nominal = float(k.get("compensator.schedule.nominal_mm", "0")) or 0.5 * (lo + hi)
    fig, a = plt.subplots(figsize=(7.5, 6.0))
    floor = -100.0  # a fixed model far from its distance overcompensates without bound
    clipped = False
    a.axvspan(lo, hi, color="0.93", zorder=0, label="calibrated range")
    for series, style, label in (
            ("gain", "o-", "calibrated at each distance (in situ)"),
            ("gain_nominal", "s--", f"nominal model ({nominal:g} mm), fixed"),
            ("gain_scheduled", "D-", "scheduled on the field channel")):
        g = [100 * float(r[series]) for r in rows]
        line, = a.plot(x, [max(floor, v) for v in g], style, label=label)
        below = [xi for xi, v in zip(x, g) if v < floor]
        if below:  # clipped: marked on the floor, and said so in the legend
            a.plot(below, [floor] * len(below), "v", color=line.get_color(), markersize=9,
                   label=f"below {floor:g}% (drawn at {floor:g}%; the table has the value)"
                   if not clipped else None)
            clipped = True
    for i in range(sets):
        d = lo + (hi - lo) * i / (sets - 1)
        a.axvline(d, color="0.5", lw=0.8, ls=":", zorder=1)
    a.set_xlabel(f"sensing distance [mm] ({key})" if key.endswith("distance_mm") else key)
    a.set_ylabel("compensation gain [%]")
    low = min(100 * float(r[s]) for r in rows for s in ("gain", "gain_nominal", "gain_scheduled"))
    a.set_ylim(max(floor - 5, min(0, low - 10)), 100)
    a.grid(True, alpha=0.3)
    b = a.twinx()
    b.plot(x, [float(r["hme_before"]) for r in rows], "k.", alpha=0.5, label="HME before")
    b.set_ylabel("HME before [electrical deg]")
    b.set_yscale("log")
    # Ticks at 1, 2 and 5 of every decade, so that a span of less than a decade is labelled.
    b.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    b.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    b.yaxis.set_minor_formatter(NullFormatter())
    handles = a.get_legend_handles_labels()[0] + b.get_legend_handles_labels()[0]
    labels = a.get_legend_handles_labels()[1] + b.get_legend_handles_labels()[1]
    fig.legend(handles, labels, fontsize=8, loc="lower center", ncol=2, frameon=False)
    a.set_title(f"type calibration at {sets} distances (dotted), {lo:g}-{hi:g} mm", fontsize=10)
    fig.tight_layout(rect=(0, 0.17, 1, 1))  # room for the legend's three rows
    fig.savefig(f"{out_dir}/schedule_gain.{fmt}", dpi=120)
    set_at = [lo + (hi - lo) * i / (sets - 1) for i in range(sets)] if sets > 1 else []
    print(f"| distance [mm] | HME before [deg] | calibrated there | nominal ({nominal:g} mm) "
          "| scheduled |")
    print("|---|---|---|---|---|")
    for xi, r in zip(x, rows):
        where = " (set)" if any(abs(xi - d) < 1e-9 for d in set_at) else (
            " (outside)" if not lo - 1e-9 <= xi <= hi + 1e-9 else "")
        print(f"| {xi:g}{where} | {float(r['hme_before']):.3g} | "
              + " | ".join(f"{100 * float(r[c]):.1f}%" for c in ("gain", "gain_nominal",
                                                                 "gain_scheduled")) + " |")


if __name__ == "__main__":
    if len(sys.argv) not in (4, 5) or (len(sys.argv) == 5 and sys.argv[4] not in ("png", "svg", "pdf")):
        sys.exit(__doc__)
    main(*sys.argv[1:])
