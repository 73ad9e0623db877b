#!/usr/bin/env python3
"""The measured numbers the documentation quotes, regenerated from the commands that measure
them. Each sits in a part of a page between `<!-- generated: NAME -->` and
`<!-- end generated -->`:

  README.md                first-run          `xmrsim run`'s summary lines (the built-in default)
  docs/tutorials/first_run.md  first-run-full `xmrsim run`'s whole report
  docs/compensator.md      distance-sweep     amr_distance_sweep over 0.2:1.5:14 mm: statuses,
                                              the gain's range and mean
                           schedule-table     amr_schedule over 1.0:2.6:17 mm: the gains of the
                                              in-situ, nominal and scheduled models
                                              (tools/plot_schedule.py's table)
  docs/sweeps.md           lot                the 200-sensor lot of amr_lot: its command and
                                              tools/lot_table.py's tables

With --lot DIR it only runs the lot's sweep into DIR (tools/docs_figures.sh draws its figure).

Without --check the parts are rewritten. With --check nothing is written and the command exits 1
when a part's text differs from a fresh measurement beyond the tolerance: the same words, and
every number within 2% (or 0.002 absolute) of the measured one.

usage: doc_numbers.py XMRSIM SOURCE_DIR [--check | --lot DIR]
"""
import functools
import os
import re
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import doc_parts  # noqa: E402  (tools/: the generated parts of a page)
import xmr_csv  # noqa: E402

NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def run(*args):
    return subprocess.run(list(args), capture_output=True, text=True, check=True).stdout


@functools.lru_cache(maxsize=None)
def run_report(xmrsim):  # `xmrsim run`'s report, once for both pages that quote it
    return run(xmrsim, "run")


def first_run(xmrsim, whole):
    out = run_report(xmrsim).rstrip("\n").split("\n")
    if not whole:
        out = [l for l in out if re.match(r"(xmrsim run|before|after|gain) ?[:=]?", l)]
    return "```text\n$ ./build/xmrsim run\n" + "\n".join(out) + "\n```"


def distance_sweep(xmrsim, src):
    with tempfile.TemporaryDirectory() as work:
        run(xmrsim, "-q", "sweep", os.path.join(src, "scenarios", "amr_distance_sweep.yaml"),
            "--set", "scale.distance_mm=0.2:1.5:14", "-j", "2", "-o", os.path.join(work, "s"))
        rows = xmr_csv.rows(os.path.join(work, "s", "sweep.csv"))
    d = [float(r["scale.distance_mm"]) for r in rows]
    g = [100 * float(r["gain"]) for r in rows]
    ok = sum(r["status"] == "ok" for r in rows)
    lo, hi = min(range(len(g)), key=g.__getitem__), max(range(len(g)), key=g.__getitem__)
    return (f"`xmrsim sweep scenarios/amr_distance_sweep.yaml --set scale.distance_mm=0.2:1.5:14`: "
            f"{ok} of {len(rows)} points `ok`; the gain runs from {g[lo]:.1f}% (at {d[lo]:g} mm) "
            f"to {g[hi]:.1f}% (at {d[hi]:g} mm), with a mean of {sum(g) / len(g):.1f}% over the "
            f"points (at the first, {d[0]:g} mm, {g[0]:.1f}%; at the last, {d[-1]:g} mm, "
            f"{g[-1]:.1f}%).")


def schedule_table(xmrsim, src):
    with tempfile.TemporaryDirectory() as work:
        out = os.path.join(work, "s")
        run(xmrsim, "-q", "sweep", os.path.join(src, "scenarios", "amr_schedule.yaml"),
            "--set", "scale.distance_mm=1.0:2.6:17", "-j", "2", "-o", out)
        table = run("/usr/bin/python3", os.path.join(src, "tools", "plot_schedule.py"),
                    os.path.join(out, "sweep.csv"), os.path.join(out, "sweep_scenario.yaml"), work)
    rows = []
    for line in table.strip().split("\n")[2:]:
        c = [x.strip() for x in line.strip("|").split("|")]
        rows.append((float(c[0].split()[0]), c[0], *(float(v.rstrip("%")) for v in c[1:])))
    between = [r for r in rows if "(" not in r[1]]  # neither a set's distance nor outside
    worst = max(abs(r[5] - r[3]) for r in between)
    others = [r for r in rows if "(outside)" not in r[1] and r[4] != r[3]]
    lead = sum(r[5] - r[4] for r in others) / len(others)
    return (table.strip() + "\n\n" +
            f"Between the sets ({between[0][0]:g} to {between[-1][0]:g} mm), the schedule is "
            f"within {worst:.1f} points of a calibration made at each distance; inside the "
            f"calibrated range it is above the nominal model at every distance but the nominal "
            f"one, by {lead:.1f} points on average.")


# The lot: amr_lot's tolerances, 200 sensors (scenarios/amr_lot.yaml gives each one's reason).
LOT_SAMPLES = ["scale.distance_mm=normal(1.3,0.15)", "film.width_um=normal(20,0.3)",
               "film.thickness_nm=normal(30,1)", "film.hk_median_mT=lognormal(0.5,0.1)",
               "film.hk_sigma=uniform(0.2,0.4)", "film.easy_axis_mean_deg=normal(0,1)",
               "scale.pitch_sigma_um=uniform(0,2)", "electronics.offset_a_mV=normal(0,3)",
               "electronics.offset_b_mV=normal(0,3)", "electronics.gain_mismatch=normal(0,0.01)",
               "electronics.phase_error_deg=normal(0,0.5)"]
LOT_ARGS = ["-j", "2", "--count", "200", "--seed", "2018"]


def run_lot(xmrsim, src, out):
    args = [xmrsim, "-q", "sweep", os.path.join(src, "scenarios", "amr_lot.yaml"), "-o", out,
            "--force", *LOT_ARGS]
    for sample in LOT_SAMPLES:
        args += ["--sample", sample]
    run(*args)


def lot(xmrsim, src):
    command = ["./build/xmrsim sweep scenarios/amr_lot.yaml -o lot " + " ".join(LOT_ARGS) + " \\"]
    for i in range(0, len(LOT_SAMPLES), 2):
        pair = " ".join(f"--sample '{x}'" for x in LOT_SAMPLES[i:i + 2])
        command.append("  " + pair + (" \\" if i + 2 < len(LOT_SAMPLES) else ""))
    with tempfile.TemporaryDirectory() as work:
        run_lot(xmrsim, src, os.path.join(work, "lot"))
        rows = xmr_csv.rows(os.path.join(work, "lot", "sweep.csv"))
        tables = run("/usr/bin/python3", os.path.join(src, "tools", "lot_table.py"),
                     os.path.join(work, "lot"))
    ok = sum(r["status"] == "ok" for r in rows)
    return ("```sh\n" + "\n".join(command) +
            "\n/usr/bin/python3 tools/lot_table.py lot      # the tables below\n```\n\n" +
            f"{ok} of the {len(rows)} sensors are `ok`. Beside the paper's measured samples "
            "(Tables A1 and A2, `tools/data`):\n\n" + tables.strip())


def same(documented, measured):
    """The same words, and each number within 2% (or 0.002) of the measured one."""
    if NUMBER.sub("#", documented) != NUMBER.sub("#", measured):
        return False
    for a, b in zip(NUMBER.findall(documented), NUMBER.findall(measured)):
        x, y = float(a), float(b)
        if abs(x - y) > max(0.02 * abs(y), 0.002):
            return False
    return True


def main(xmrsim, src, check):
    xmrsim = os.path.abspath(xmrsim)
    parts = {
        "README.md": {"first-run": lambda: first_run(xmrsim, False)},
        "docs/tutorials/first_run.md": {"first-run-full": lambda: first_run(xmrsim, True)},
        "docs/compensator.md": {"distance-sweep": lambda: distance_sweep(xmrsim, src),
                                "schedule-table": lambda: schedule_table(xmrsim, src)},
        "docs/sweeps.md": {"lot": lambda: lot(xmrsim, src)},
    }
    stale = []
    for page, items in parts.items():
        path = os.path.join(src, page)
        text = open(path).read()
        for name, measure in items.items():
            documented = doc_parts.body(text, name, page)
            measured = measure()
            if not same(documented, measured):
                stale.append(f"{page}: part {name} differs from the measurement:\n"
                             f"  documented: {documented}\n  measured:   {measured}")
            text = doc_parts.replace(text, name, measured, page)
        if not check:
            open(path, "w").write(text)
    for s in stale:
        print(s, file=sys.stderr)
    if check:
        return 1 if stale else 0
    print(f"rewrote the parts of {len(parts)} pages ({len(stale)} had changed)")
    return 0


if __name__ == "__main__":
    if "--lot" in sys.argv:
        i = sys.argv.index("--lot")
        run_lot(os.path.abspath(sys.argv[1]), sys.argv[2], sys.argv[i + 1])
        sys.exit(0)
    args = [a for a in sys.argv[1:] if a != "--check"]
    if len(args) != 2:
        sys.exit(__doc__)
    sys.exit(main(args[0], args[1], "--check" in sys.argv))
