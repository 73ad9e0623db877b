#!/usr/bin/python3
"""HME before and after compensation against the first swept key of an `xmrsim sweep`.

usage: plot_sweep.py SWEEP.csv OUT_DIR
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def main(csv_path, out_dir):
    rows = list(csv.DictReader(open(csv_path)))
    if not rows:
        sys.exit(f"{csv_path}: no rows")
    key = list(rows[0].keys())[0]
    ok = [r for r in rows if r["status"] == "ok"]
    refused = [r for r in rows if r["status"] == "not_compensated"]
    weak = [r for r in rows if r["status"] == "field_too_weak"]
    rated = [r for r in rows if r["hme_before"] not in ("", "nan")]
    fig, a = plt.subplots(figsize=(7, 4))
    a.plot([float(r[key]) for r in rated], [float(r["hme_before"]) for r in rated], "o-",
           label="before")
    a.plot([float(r[key]) for r in ok], [float(r["hme_after"]) for r in ok], "s-", label="after")
    if refused:  # the calibration refused its model: the output was left as it was
        a.plot([float(r[key]) for r in refused], [float(r["hme_before"]) for r in refused], "x",
               color="red", markersize=10, label="not compensated (identity)")
    if weak:  # outside the working range: the readings' vector length collapsed
        lo = min(float(r[key]) for r in weak)
        a.axvspan(lo - 0.5 * (float(rows[1][key]) - float(rows[0][key])) if len(rows) > 1 else lo,
                  max(float(r[key]) for r in weak), color="0.85", zorder=0,
                  label="field too weak (outside the working range)")
    a.set_xlabel(key)
    a.set_ylabel("HME [electrical deg]")
    a.set_yscale("log")
    a.legend()
    title = f"{len(ok)} of {len(rows)} points compensated, {len(refused)} refused"
    if weak:
        title += f", {len(weak)} outside the working range"
    a.set_title(title)
    fig.tight_layout()
    fig.savefig(f"{out_dir}/hme_vs_{key.replace('.', '_')}.png", dpi=120)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(*sys.argv[1:])
