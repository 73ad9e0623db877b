#!/usr/bin/python3
"""tools/plot_sweep.py on synthetic sweeps: every point is drawn or marked and counted, flagged
points never at their values, errors marked, legends bounded (a lot plots its quantiles, a
second key of many values a colour bar).

usage: plot_sweep_check.py TOOLS_DIR
"""
import csv
import os
import sys
import tempfile

sys.path.insert(0, sys.argv[1])
import plot_sweep  # noqa: E402

# As app/sweep.cc writes them: units in brackets.
COLUMNS = ["hme_before [deg]", "hme_after [deg]", "gain", "min_amplitude_ratio", "min_field [mT]",
           "status"]


def write(folder, keys, rows, sampled=()):
    path = os.path.join(folder, "sweep.csv")
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(keys + COLUMNS)
        w.writerows(rows)
    scen = os.path.join(folder, "sweep_scenario.yaml")
    with open(scen, "w") as f:
        f.write("# the resolved base scenario of this sweep; swept: --set scale.distance_mm=0.2:1:9"
                + "".join(f" --sample {k}=normal(1,0.1)" for k in sampled) + "\n")
        f.write("name: synthetic\nsensor: amr\n")
    return path, scen


def data_lines(ax):
    return [l for l in ax.get_lines() if l.get_transform() == ax.transData]


failures = []


def check(cond, what):
    if not cond:
        failures.append(what)


with tempfile.TemporaryDirectory() as d:
    # One key: 4 ok, 1 refused, 3 beyond the working range at absurd HME, 2 errors.
    rows = [[0.2 + 0.1 * i, 0.01 * (i + 1), 0.004 * (i + 1), 0.6, 0.99, 50, "ok"] for i in range(4)]
    rows.append([0.6, 0.06, 0.06, 0.0, 0.98, 40, "not_compensated"])
    rows += [[0.7 + 0.1 * i, 300.0, 300.0, 0.0, 0.05, 0.5, "field_too_weak"] for i in range(3)]
    rows += [[1.0, "nan", "nan", "nan", "nan", "nan", "error: ellipse fit failed"],
             [1.1, "nan", "nan", "nan", "nan", "nan", "error: x"]]
    csv_path, scen = write(d, ["scale.distance_mm"], rows)
    fig = plot_sweep.main(csv_path, scen, d, "png")
    hme, gain = fig.axes[0], fig.axes[1]
    title = hme.get_title()
    for part in ("synthetic", "4 of 10 points compensated", "1 refused",
                 "3 outside the working range", "2 errors"):
        check(part in title, f"title '{title}' lacks '{part}'")
    top = max(max(l.get_ydata()) for l in data_lines(hme))
    check(top < 1.0, f"a flagged point is drawn at its value ({top})")
    labels = {l.get_label(): l for l in hme.get_lines()}
    check("error (see sweep.csv)" in labels and len(labels["error (see sweep.csv)"].get_xdata()) == 2,
          "the two errors are not marked")
    weak = labels.get("field too weak (outside the working range)")
    check(weak is not None and len(weak.get_xdata()) == 3, "the three flagged points are not marked")
    check(any(len(l.get_ydata()) == 5 for l in data_lines(gain)),
          "no gain curve of the 4 ok points and the refused one (at 0)")
    check(os.path.exists(os.path.join(d, "hme_vs_scale_distance_mm.png")), "no PNG written")

with tempfile.TemporaryDirectory() as d:
    # A lot: 5 grid points x 20 samples of a sampled key: quantiles, not 20 lines.
    rows = [[0.2 + 0.1 * i, 1 + 0.01 * k, 0.01 * (i + 1), 0.004, 0.6, 0.99, 50, "ok"]
            for i in range(5) for k in range(20)]
    csv_path, scen = write(d, ["scale.distance_mm", "film.width_um"], rows, ["film.width_um"])
    fig = plot_sweep.main(csv_path, scen, d, "png")
    legend = fig.axes[0].get_legend()
    n = len(legend.get_texts()) if legend else 0
    check(0 < n <= 4, f"lot legend has {n} entries")
    check("lot" in fig.axes[0].get_title(), "lot title does not say so")
    check(all(len(l.get_ydata()) == 5 for l in data_lines(fig.axes[0])), "lot lines not per grid x")

with tempfile.TemporaryDirectory() as d:
    # A grid of two keys, the second with 12 values: a colour bar, no 24-entry legend.
    rows = [[0.2 + 0.1 * i, 10 + j, 0.01 * (i + 1), 0.004, 0.6, 0.99, 50, "ok"]
            for i in range(4) for j in range(12)]
    csv_path, scen = write(d, ["scale.distance_mm", "film.width_um"], rows)
    fig = plot_sweep.main(csv_path, scen, d, "png")
    check(len(fig.axes) == 3, "no colour bar for 12 values of the second key")
    legend = fig.axes[0].get_legend()
    check(legend is None or len(legend.get_texts()) <= 4, "legend lists every value")

if failures:
    sys.exit("\n".join(failures))
print("plot_sweep: every check passed")
