#!/usr/bin/env python3
"""The lot's distributions beside the paper's measured samples, as the Markdown that README.md
and docs/sweeps.md show: quantiles of HME before and of the gain for the lot (report.json of
`xmrsim sweep --sample ... --count N`) and for Tables A1 (AMR) and A2 (TMR) of Domajnko & Krizaj
2018 (tools/data); the rank correlation (Spearman) of the gain with HME before, for the lot and
for each table; then the lot's rank correlations of HME before and of the gain with each sampled
key, largest first.

usage: lot_table.py LOT_DIR [PAPER_DIR]   (LOT_DIR holds report.json and sweep.csv; PAPER_DIR:
default tools/data beside this file)
"""
import csv
import json
import os
import sys

import xmr_csv  # tools/: sweep.csv by column name, units in brackets


def quantile(values, q):  # linear between order statistics, as the lot report's
    v = sorted(values)
    pos = q * (len(v) - 1)
    lo = int(pos)
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (v[hi] - v[lo]) * (pos - lo)


def paper(path):
    with open(path) as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    return ([float(r["hme_before_deg"]) for r in rows], [float(r["relative_improvement"]) for r in rows])


def ranks(v):  # average ranks of ties
    order = sorted(range(len(v)), key=lambda i: v[i])
    r = [0.0] * len(v)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and v[order[j + 1]] == v[order[i]]:
            j += 1
        for k in range(i, j + 1):
            r[order[k]] = (i + j) / 2
        i = j + 1
    return r


def spearman(a, b):
    ra, rb = ranks(a), ranks(b)
    ma, mb = sum(ra) / len(ra), sum(rb) / len(rb)
    cov = sum((x - ma) * (y - mb) for x, y in zip(ra, rb))
    va = sum((x - ma) ** 2 for x in ra)
    vb = sum((y - mb) ** 2 for y in rb)
    return cov / (va * vb) ** 0.5


def main(lot_dir, paper_dir):
    with open(os.path.join(lot_dir, "report.json")) as f:
        rep = json.load(f)
    rows = [r for r in xmr_csv.rows(os.path.join(lot_dir, "sweep.csv"))
            if r["status"] in ("ok", "not_compensated", "field_too_weak")]
    lot = ([float(r["hme_before"]) for r in rows], [float(r["gain"]) for r in rows])
    amr = paper(os.path.join(paper_dir, "paper_table_a1_amr.csv"))
    tmr = paper(os.path.join(paper_dir, "paper_table_a2_tmr.csv"))
    qs = [("p05", 0.05), ("p25", 0.25), ("median", 0.5), ("p75", 0.75), ("p95", 0.95)]
    print("| | n | 5% | 25% | median | 75% | 95% |")
    print("|---|---|---|---|---|---|---|")
    h, g = rep["hme_before_deg"], rep["gain"]
    print(f"| HME before [deg], the lot | {h['count']} | "
          + " | ".join(f"{h[k]:.3g}" for k, _ in qs) + " |")
    for name, (hme, _) in (("Table A1 (AMR)", amr), ("Table A2 (TMR)", tmr)):
        print(f"| HME before [deg], {name} | {len(hme)} | "
              + " | ".join(f"{quantile(hme, q):.3g}" for _, q in qs) + " |")
    print(f"| gain, the lot | {g['count']} | " + " | ".join(f"{100 * g[k]:.0f}%" for k, _ in qs)
          + " |")
    for name, (_, gain) in (("Table A1 (AMR)", amr), ("Table A2 (TMR)", tmr)):
        print(f"| gain, {name} | {len(gain)} | "
              + " | ".join(f"{100 * quantile(gain, q):.0f}%" for _, q in qs) + " |")
    print()
    print("| rank correlation of the gain with HME before | the lot | Table A1 (AMR) | "
          "Table A2 (TMR) |")
    print("|---|---|---|---|")
    print(f"| Spearman | {spearman(*lot):+.2f} | {spearman(*amr):+.2f} | {spearman(*tmr):+.2f} |")
    print()
    print("| sampled key | rank correlation with HME before | with the gain |")
    print("|---|---|---|")
    sens = [s for s in rep["sensitivity"] if s.get("sampled")]
    sens.sort(key=lambda s: -abs(s["hme_before_rank_correlation"]))
    for s in sens:
        print(f"| `{s['key']}` | {s['hme_before_rank_correlation']:+.2f} | "
              f"{s['gain_rank_correlation']:+.2f} |")


if __name__ == "__main__":
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data")
    main(sys.argv[1], sys.argv[2] if len(sys.argv) == 3 else here)
