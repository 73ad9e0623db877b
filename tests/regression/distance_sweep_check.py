#!/usr/bin/python3
"""A sensing-distance sweep from 0.2 mm past the working range's end: HME before never falls by
more than 3% from one point to the next inside the range, the range ends once (every point
beyond is field_too_weak, never an error or a rated point), the grid reaches beyond it, and
sweep's working-range summary line names the last point inside and the first flagged.

usage: distance_sweep_check.py XMRSIM SCENARIO.yaml START:STOP:COUNT
"""
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))
import xmr_csv  # noqa: E402  (sweep.csv by column name)

xmrsim, scenario, grid = sys.argv[1:4]
with tempfile.TemporaryDirectory() as d:
    out = os.path.join(d, "sweep")
    printed = subprocess.run([xmrsim, "sweep", scenario, "--set", f"scale.distance_mm={grid}",
                              "-j", "2", "-o", out], check=True, capture_output=True,
                             text=True)
    rows = sorted(xmr_csv.rows(os.path.join(out, "sweep.csv")),
                  key=lambda r: float(r["scale.distance_mm"]))
failures = []
inside = [r for r in rows if r["status"] in ("ok", "not_compensated")]
beyond = [r for r in rows if r["status"] == "field_too_weak"]
others = [r for r in rows if r not in inside and r not in beyond]
if others:
    failures.append(f"{len(others)} points neither rated nor flagged: "
                    + "; ".join(f"{r['scale.distance_mm']} mm: {r['status']}" for r in others))
if not beyond:
    failures.append("the grid does not reach the working range's end")
if inside and beyond and float(beyond[0]["scale.distance_mm"]) < float(inside[-1]["scale.distance_mm"]):
    failures.append(f"flagged at {beyond[0]['scale.distance_mm']} mm but rated again at "
                    f"{inside[-1]['scale.distance_mm']} mm: the range does not end once")
summary = [l for l in (printed.stdout + printed.stderr).splitlines()
           if l.startswith("working range along scale.distance_mm:")]
if inside and beyond:
    want = (f"inside up to {inside[-1]['scale.distance_mm']} ", 
            f"flagged from {beyond[0]['scale.distance_mm']} ")
    if len(summary) != 1 or not all(w in summary[0] for w in want):
        failures.append(f"the summary line {summary!r} does not name {want[0].strip()!r} and "
                        f"{want[1].strip()!r}")
worst = (0.0, None)
for a, b in zip(inside, inside[1:]):
    fall = 1.0 - float(b["hme_before"]) / float(a["hme_before"])
    if fall > worst[0]:
        worst = (fall, b["scale.distance_mm"])
if worst[0] > 0.03:
    failures.append(f"HME before falls by {100 * worst[0]:.2f}% at {worst[1]} mm (> 3%)")
print(f"[ measured ] {os.path.basename(scenario)}: {len(inside)} points inside "
      f"(HME {float(inside[0]['hme_before']):.4g} -> {float(inside[-1]['hme_before']):.4g} deg, "
      f"largest fall {100 * worst[0]:.2f}%), {len(beyond)} flagged from "
      f"{beyond[0]['scale.distance_mm'] if beyond else '-'} mm")
if failures:
    sys.exit("\n".join(failures))
