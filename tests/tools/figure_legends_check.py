#!/usr/bin/python3
"""The documentation's figures stay readable: every plot script that draws them (tools/plot_run.py,
plot_distance.py, plot_schedule.py), run on data of the size the docs show, gives each panel at
most 8 legend entries, a figure legend at most 8, and no text smaller than 7 pt.

usage: figure_legends_check.py XMRSIM TOOLS_DIR
"""
import os
import runpy
import subprocess
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
from matplotlib.figure import Figure  # noqa: E402

MAX_ENTRIES, MIN_POINTS = 8, 7.0
seen = []


def record(fig, *args, **kwargs):
    name = os.path.basename(str(args[0])) if args else "?"
    legends = [(f"panel {i}", ax.get_legend()) for i, ax in enumerate(fig.axes)]
    legends += [("figure", leg) for leg in fig.legends]
    for where, leg in legends:
        if leg is not None:
            seen.append((name, where, len(leg.get_texts())))
    small = [t.get_text() for t in fig.findobj(matplotlib.text.Text)
             if t.get_text().strip() and t.get_visible() and t.get_fontsize() < MIN_POINTS]
    if small:
        seen.append((name, f"text under {MIN_POINTS} pt: {small[:3]}", 99))
    return ORIGINAL(fig, *args, **kwargs)


ORIGINAL = Figure.savefig
Figure.savefig = record


def script(tools, name, *args):
    sys.argv = [name, *args]
    sys.path.insert(0, tools)
    runpy.run_path(os.path.join(tools, name), run_name="__main__")


def main(xmrsim, tools):
    with tempfile.TemporaryDirectory() as work:
        subprocess.run([xmrsim, "-q", "run", "-o", os.path.join(work, "run")], check=True)
        script(tools, "plot_run.py", os.path.join(work, "run", "dataset.h5"),
               os.path.join(work, "run", "report.json"), work)
        # Six distance sweeps as the distance figure has them: four AMR, two TMR.
        specs = []
        for i, kind in enumerate(["AMR a", "AMR b", "AMR c", "AMR d", "TMR a", "TMR b"]):
            path = os.path.join(work, f"s{i}.csv")
            with open(path, "w") as f:
                f.write("scale.distance_mm,hme_before [deg],hme_after [deg],gain,status\n")
                for k in range(18):
                    d = 0.2 + 0.2 * k
                    status = "ok" if k < 12 else "field_too_weak"
                    f.write(f"{d},{0.05 * (1 + k) ** 2},{0.02 * (1 + k) ** 2},0.6,{status}\n")
            specs.append(f"{kind}={path}")
        script(tools, "plot_distance.py", os.path.join(work, "d.png"),
               os.path.join(tools, "data"), *specs)
        sched = os.path.join(work, "sched.csv")
        with open(sched, "w") as f:
            f.write("scale.distance_mm,hme_before [deg],gain,gain_nominal,gain_scheduled,status\n")
            for k in range(17):
                f.write(f"{1.0 + 0.1 * k},{0.07 * 1.2 ** k},0.68,{-1.5 + 0.13 * k},0.6,ok\n")
        yaml = os.path.join(work, "sched.yaml")
        with open(yaml, "w") as f:
            f.write("compensator:\n  schedule:\n    sets: 5\n    from_mm: 1.2\n    to_mm: 2.4\n"
                    "    nominal_mm: 1.8\n")
        script(tools, "plot_schedule.py", sched, yaml, work)
    bad = [s for s in seen if s[2] > MAX_ENTRIES]
    for name, where, n in seen:
        print(f"{name}: {where}: {n} legend entries")
    for name, where, n in bad:
        print(f"FAIL: {name}: {where}: {n} entries; expected at most {MAX_ENTRIES}")
    figures = {s[0] for s in seen}
    if len(figures) < 4:
        print(f"FAIL: only {sorted(figures)} drew a legend")
        return 1
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:3]))
