#!/usr/bin/python3
"""Plots of one `xmrsim run`: the error against position, up and down, before and after
compensation (the paper's Fig. 8), and the calibration sweep with t1, t2 (Fig. 5/7).

usage: plot_run.py DATASET.h5 REPORT.json OUT_DIR
"""
import json
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def wrap(e):
    return (e + 180.0) % 360.0 - 180.0


def main(h5_path, report_path, out_dir):
    report = json.load(open(report_path))
    with h5py.File(h5_path, "r") as f:
        val = {k: f["validation"][k][()] for k in ("x", "y", "y_comp", "position")}
        cal = {k: f["calibration"][k][()] for k in ("x", "y", "position")}
    xu = np.unwrap(np.radians(val["x"])) * 180 / np.pi
    up = np.gradient(xu) > 0
    fig, ax = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    for a, col, title in ((ax[0], "y", "before"), (ax[1], "y_comp", "after")):
        e = wrap(val[col] - val["x"])
        a.plot(xu[up], e[up], ".", ms=1, label="moving up")
        a.plot(xu[~up], e[~up], ".", ms=1, label="moving down")
        key = "hme_before" if col == "y" else "hme_after"
        a.set_title(f"{title} compensation: HME = {report[key]:.4g} deg")
        a.set_ylabel("error [deg]")
        a.legend(markerscale=8)
    ax[1].set_xlabel("reference electrical angle [deg, unwrapped]")
    fig.tight_layout()
    fig.savefig(f"{out_dir}/error_vs_position.png", dpi=120)

    cx = np.unwrap(np.radians(cal["x"])) * 180 / np.pi
    ce = wrap(cal["y"] - cal["x"])
    c = report["params"]["calibration"]
    t1, n_dom, length = c["turn_index"], report["params"]["domains"], report["params"]["length"]
    fig, (a, b) = plt.subplots(2, 1, figsize=(8, 7))
    a.plot(np.arange(len(ce)), ce, lw=0.8)
    for idx, name in ((t1, "t1"), (c["saturation_index"], "t2")):
        a.axvline(idx, color="k", ls="--", lw=0.8)
        a.text(idx, a.get_ylim()[1], " " + name, va="top")
    a.set_xlabel("sample")
    a.set_ylabel("error y - x [deg]")
    a.set_title("calibration sweep: one way, turn (t1), back; saturation at t2")
    # The hysteretic part after the turn: the error less the pre-turn error at the same position.
    pre_x, pre_e = cx[: t1 + 1], ce[: t1 + 1]
    order = np.argsort(pre_x)
    post = slice(t1, len(cx))
    travel = np.abs(cx[post] - cx[t1])
    diff = ce[post] - np.interp(cx[post], pre_x[order], pre_e[order])
    keep = travel <= 3 * length
    b.plot(travel[keep], diff[keep], ".", ms=2, label="measured")
    # The calibrated model's own post-turn curve: each lag moves 2 phi_i from one saturation to
    # the other, -sum w_i min(s, 2 phi_i) after a down-turn-up sweep (the sign flips for up-turn-down).
    phi = np.asarray(report["params"]["phi"])
    w = np.asarray(report["params"]["w"])
    sign = -1.0 if c["direction"] == "down-turn-up" else 1.0
    s = np.linspace(0, travel[keep].max() if keep.any() else length, 400)
    model = sign * (w[None, :] * np.minimum(s[:, None], 2 * phi[None, :])).sum(axis=1)
    b.plot(s, model - model[0] + diff[0], "-", color="C3", lw=1.5,
           label=f"calibrated model ({c.get('method', 'paper')})")
    b.legend(loc="best")
    for j in range(1, n_dom + 1):
        b.axvline(j * length / n_dom, color="0.6" if j < n_dom else "k", ls=":" if j < n_dom else "--", lw=0.8)
    b.set_xlabel("travel after the turn [electrical deg]")
    b.set_ylabel("post - pre error [deg]")
    b.set_title(f"{n_dom} segments of L/N, L = {length:.4g} deg (dashed: saturation)")
    fig.tight_layout()
    fig.savefig(f"{out_dir}/calibration.png", dpi=120)


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    main(*sys.argv[1:])
