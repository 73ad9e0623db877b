#!/usr/bin/python3
"""Plots of one `xmrsim run` for a report.

error_vs_position.<fmt>: the error y - x against position, up and down, before and after
    compensation on shared axes (the paper's Fig. 8), and the up-down difference e_up - e_down
    on a common grid, which is what HME measures (its maximum, HME, is marked).
calibration.<fmt>: the calibration sweep with the turn (t1) and saturation (t2), and the
    post-turn error with the calibrated model (and, for the paper's method, its segment lines
    and plateau).

Position is in mm when the period's length is known (a scale), else in electrical degrees.

usage: plot_run.py DATASET.h5 REPORT.json OUT_DIR [FORMAT]   (FORMAT: png, svg or pdf)
"""
import json
import re
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def wrap(e):
    return (e + 180.0) % 360.0 - 180.0


def scenario_key(report, key):
    """A value of the resolved scenario (YAML text), e.g. 'distance_mm' under 'head'."""
    m = re.search(rf"^\s*{re.escape(key)}:\s*(\S+)", report.get("resolved_scenario", ""), re.M)
    return m.group(1) if m else "?"


def annotation(report):
    return (f"{report['scenario']} ({report['sensor'].upper()}, distance "
            f"{scenario_key(report, 'distance_mm')} mm, seed {report['seed']})")


def up_down_difference(xu, e, step):
    """e_up - e_down on a grid of the reference: the mean of each direction per cell."""
    up = np.gradient(xu) > 0
    lo, hi = xu.min(), xu.max()
    edges = np.arange(lo, hi + step, step)
    idx = np.clip(np.digitize(xu, edges) - 1, 0, len(edges) - 2)
    n = len(edges) - 1
    s_up, c_up = np.bincount(idx[up], e[up], n), np.bincount(idx[up], None, n)
    s_dn, c_dn = np.bincount(idx[~up], e[~up], n), np.bincount(idx[~up], None, n)
    both = (c_up > 0) & (c_dn > 0)
    centre = 0.5 * (edges[:-1] + edges[1:])
    return centre[both], s_up[both] / c_up[both] - s_dn[both] / c_dn[both]


def main(h5_path, report_path, out_dir, fmt="png"):
    report = json.load(open(report_path))
    with h5py.File(h5_path, "r") as f:
        val = {k: f["validation"][k][()] for k in f["validation"]
               if k in ("x", "y", "y_comp", "y_comp_scheduled")}
        cal = {k: f["calibration"][k][()] for k in ("x", "y")}
    if "y_comp" not in val:
        sys.exit(f"{h5_path}: no y_comp (the dataset was not compensated)")
    xu = np.unwrap(np.radians(val["x"])) * 180 / np.pi
    period_mm = report.get("period_length_m", 0.0) * 1e3
    to_pos = (lambda d: (d - xu.min()) / 360.0 * period_mm) if period_mm > 0 else (lambda d: d)
    pos_label = ("position [mm], from the lowest visited" if period_mm > 0
                 else "reference electrical angle [deg]")
    up = np.gradient(xu) > 0
    # A scheduled run: the schedule's output too, what the encoder runs across distances.
    sched = report.get("schedule")
    scheduled = "y_comp_scheduled" in val and bool(sched)
    # (column, panel title, difference label, HME)
    cols = [("y", "before compensation", "before", report["hme_before"]),
            ("y_comp", "after, in-situ calibration" if scheduled else "after compensation",
             "in situ" if scheduled else "after", report["hme_after"])]
    if scheduled:
        cols.append(("y_comp_scheduled", "after, distance schedule", "schedule",
                     sched["hme_after_scheduled_deg"]))
    fig, ax = plt.subplots(len(cols) + 1, 1, sharex=True, figsize=(10, 2.8 * (len(cols) + 1)))
    errors = {c: wrap(val[c] - val["x"]) for c, *_ in cols}
    lim = max(np.abs(e).max() for e in errors.values()) * 1.05
    for a, (col, title, _, h) in zip(ax, cols):
        e = errors[col]
        a.plot(to_pos(xu[up]), e[up], ".", ms=1, label="moving up")
        a.plot(to_pos(xu[~up]), e[~up], ".", ms=1, label="moving down")
        a.set_title(f"{title}: HME = {h:.4g} el. deg")
        a.set_ylabel("error y - x [el. deg]")
        a.set_ylim(-lim, lim)  # shared scale: the panels compare by eye
        if col == "y":  # one key for the panels, outside the data
            a.legend(markerscale=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=9)
    step = max(np.median(np.abs(np.diff(xu))), 1e-9) * 4
    diff = ax[len(cols)]
    for (col, _, label, h), colour in zip(cols, ("C0", "C3", "C2")):
        gx, d = up_down_difference(xu, errors[col], step)
        diff.plot(to_pos(gx), d, "-", lw=0.8, color=colour, label=f"{label} (HME {h:.3g})")
        diff.axhline(h, color=colour, ls=":", lw=0.8)
        diff.axhline(-h, color=colour, ls=":", lw=0.8)
    diff.set_ylabel("e_up - e_down [el. deg]")
    diff.set_title("up-down difference (dotted: +-HME)")
    diff.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=9)
    diff.set_xlabel(pos_label)
    fig.suptitle(annotation(report), fontsize=10)
    fig.tight_layout()
    fig.savefig(f"{out_dir}/error_vs_position.{fmt}", dpi=120)

    ce = wrap(cal["y"] - cal["x"])
    cx = np.unwrap(np.radians(cal["x"])) * 180 / np.pi
    c = report["params"]["calibration"]
    t1, t2 = c["turn_index"], c["saturation_index"]
    n_dom, length = report["params"]["domains"], report["params"]["length"]
    fig, (a, b) = plt.subplots(2, 1, figsize=(8, 7.5))
    a.plot(np.arange(len(ce)), ce, lw=0.8)
    top = a.get_ylim()[1]
    # t1's label left of its line, t2's right of its own: they never overlap, however close.
    for idx, name, dx, ha in ((t1, "t1: turn", -4, "right"), (t2, "t2: saturated", 4, "left")):
        a.axvline(idx, color="k", ls="--", lw=0.8)
        a.annotate(name, (idx, top), xytext=(dx, -2), textcoords="offset points", va="top",
                   ha=ha, fontsize=9, bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="0.7"))
    a.set_xlabel("sample")
    a.set_ylabel("error y - x [el. deg]")
    a.set_title("calibration sweep: one way, turn (t1), back; saturated from t2")
    # The hysteretic part after the turn: the error less the pre-turn error at the same position.
    pre_x, pre_e = cx[: t1 + 1], ce[: t1 + 1]
    order = np.argsort(pre_x)
    travel = np.abs(cx[t1:] - cx[t1])
    diff = ce[t1:] - np.interp(cx[t1:], pre_x[order], pre_e[order])
    keep = travel <= 2 * length
    b.plot(travel[keep], diff[keep], ".", ms=2, color="0.5", label="measured")
    # The paper's segment lines: slope k_j over segment j of L / N, continuous, then the plateau.
    # Drawn for the paper's method only: the whole-sweep fit's model is the curve below.
    slopes = c.get("slopes", []) if c.get("method", "paper") == "paper" else []
    if slopes:
        seg = length / len(slopes)
        level = diff[0]
        for j, k in enumerate(slopes):
            s0 = j * seg
            b.plot([s0, s0 + seg], [level, level + k * seg], "-", color="C0", lw=2,
                   label="segment lines (paper)" if j == 0 else None)
            level += k * seg
        b.plot([length, 2 * length], [level, level], "--", color="C0", lw=2, label="plateau")
    # The calibrated model's post-turn curve: each lag moves 2 phi_i from one saturation to the
    # other: -sum w_i min(s, 2 phi_i) after a down-turn-up sweep (the sign flips otherwise).
    phi = np.asarray(report["params"]["phi"])
    w = np.asarray(report["params"]["w"])
    sign = -1.0 if c["direction"] == "down-turn-up" else 1.0
    s = np.linspace(0, 2 * length, 400)
    model = sign * (w[None, :] * np.minimum(s[:, None], 2 * phi[None, :])).sum(axis=1)
    b.plot(s, model - model[0] + diff[0], "-", color="C3", lw=1.5,
           label=f"calibrated model ({c.get('method', 'paper')})")
    for j in range(1, n_dom + 1):
        b.axvline(j * length / n_dom, color="0.6" if j < n_dom else "k",
                  ls=":" if j < n_dom else "--", lw=0.8)
    b.legend(loc="best", fontsize=9)
    b.set_xlabel("travel after the turn [el. deg]")
    b.set_ylabel("post - pre error [el. deg]")
    b.set_title(f"N = {n_dom} segments of L/N, L = {length:.4g} el. deg (dashed: saturation)")
    fig.suptitle(annotation(report), fontsize=10)
    fig.tight_layout()
    fig.savefig(f"{out_dir}/calibration.{fmt}", dpi=120)


if __name__ == "__main__":
    if len(sys.argv) not in (4, 5) or (len(sys.argv) == 5 and sys.argv[4] not in ("png", "svg", "pdf")):
        sys.exit(__doc__)
    main(*sys.argv[1:])
