#!/usr/bin/env python3
"""The measured numbers the documentation quotes, regenerated from what measures them: the
commands (`xmrsim run`, `xmrsim sweep`, tools/ scripts) and the tests, whose numbers
xmr::testing::Measured records (tests/support/measured.h; the test's own assertions bound each).
Each sits in a part of a page between `<!-- generated: NAME -->` and `<!-- end generated -->`:

  README.md                    first-run       `xmrsim run`'s summary lines (the built-in default)
  docs/tutorials/first_run.md  first-run-full  `xmrsim run`'s whole report
  docs/compensator.md          modes, known-answer, held-out-veto, position-order, foreign: the
                               compensator's tests; distance-sweep: amr_distance_sweep over
                               0.2:1.5:14 mm; schedule-*: amr_schedule over 1.0:2.6:17 mm
                               (tools/plot_schedule.py's table) and with linear interpolation;
                               runout: `xmrsim run` of amr_runout_schedule
  docs/pipeline.md             working-range (amr_distance_sweep over 0.2:3.0:15 mm),
                               relative-amplitude, layouts, suitability (`xmrsim run --json`)
  docs/firmware.md             fixed-point: the fixed-point cores' test
  docs/fitting.md              refinement: the refinement's tests and tmr_refined
  docs/sweeps.md               range-line: the sweep's last line; lot: the 200-sensor lot of
                               amr_lot, its command and tools/lot_table.py's tables

The benchmarks' tables are tools/bench_numbers.py's (timings, which no test compares).

With --lot DIR it only runs the lot's sweep into DIR (tools/docs_figures.sh draws its figure).

Without --check the parts are rewritten. With --check nothing is written and the command exits 1
when a part's text differs from a fresh measurement beyond the tolerance: the same words, and
every number within 2% (or 0.002 absolute) of the measured one.

usage: doc_numbers.py XMRSIM SOURCE_DIR [--check | --lot DIR]
"""
import functools
import itertools
import json
import math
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


_WORK = tempfile.TemporaryDirectory()  # every sweep's output, for the whole run
_SWEEPS = itertools.count()


@functools.lru_cache(maxsize=None)
def sweep(xmrsim, src, scenario, *sets):
    """`xmrsim sweep scenarios/SCENARIO.yaml --set ... -j 2`, once per set of arguments:
    (its folder, its rows keyed by column name without unit, what it printed)."""
    out = os.path.join(_WORK.name, f"sweep{next(_SWEEPS)}")
    args = [xmrsim, "sweep", os.path.join(src, "scenarios", scenario + ".yaml"), "-j", "2",
            "-o", out]
    for kv in sets:
        args += ["--set", kv]
    printed = run(*args)
    return out, xmr_csv.rows(os.path.join(out, "sweep.csv")), printed


@functools.lru_cache(maxsize=None)
def measured(xmrsim, binary, test):
    """What the test `test` of build/tests/BINARY records with xmr::testing::Measured
    (tests/support/measured.h): {name: value}. The test's own assertions bound those values."""
    binary = os.path.join(os.path.dirname(xmrsim), "tests", binary)
    with tempfile.TemporaryDirectory() as work:
        out = os.path.join(work, "t.json")
        subprocess.run([binary, f"--gtest_filter={test}", f"--gtest_output=json:{out}"],
                       capture_output=True, text=True, check=True)
        report = json.load(open(out))
    suite, name = test.split(".", 1)
    for s in report["testsuites"]:
        for t in s["testsuite"]:
            if s["name"] == suite and t["name"] == name:
                fields = {k: v for k, v in t.items() if k not in GTEST_FIELDS}
                return {k: float(v) for k, v in fields.items()}
    raise SystemExit(f"{binary}: no test {test}")


GTEST_FIELDS = {"name", "file", "line", "status", "result", "timestamp", "time", "classname",
                "failures", "value_param", "type_param"}


@functools.lru_cache(maxsize=None)
def run_report(xmrsim):  # `xmrsim run`'s report, once for both pages that quote it
    return run(xmrsim, "run")


def first_run(xmrsim, whole):
    out = run_report(xmrsim).rstrip("\n").split("\n")
    if not whole:
        out = [l for l in out if re.match(r"(xmrsim run|before|after|gain) ?[:=]?", l)]
    return "```text\n$ ./build/xmrsim run\n" + "\n".join(out) + "\n```"


def distance_sweep(xmrsim, src):
    _, rows, _ = sweep(xmrsim, src, "amr_distance_sweep", "scale.distance_mm=0.2:1.5:14")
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
    _, table = schedule_sweep(xmrsim, src)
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


def pct(v):
    return f"{100 * v:.1f}%"


# docs/compensator.md: what the compensator's tests measure (tests/support/measured.h), each
# sentence naming the test that measures and bounds it.

def modes(xmrsim):
    inv = measured(xmrsim, "compensator_test", "Inverse.CompensationLeavesNoHysteresis")
    out = measured(xmrsim, "compensator_test", "Calibration.OutputFedModelCompensatesItsOwnSweep")
    cm = measured(xmrsim, "compensator_test",
                  "Calibration.CommonModeHarmonicsThreeTimesTheHysteresisDoNotLeak")
    return (f"- On a log of a known model (`Inverse.CompensationLeavesNoHysteresis`), the inverse "
            f"leaves an HME of {inv['hme_inverse_deg']:.1e} deg of {inv['hme_before_deg']:.2f} "
            f"deg, rounding error; feed-output with the same reference-fed parameters leaves "
            f"{pct(inv['hme_feed_output_deg'] / inv['hme_before_deg'])} of it.\n"
            f"- Calibrated on the output instead (the paper's default, N = 8, "
            f"`Calibration.OutputFedModelCompensatesItsOwnSweep`, at least 95%), feed-output "
            f"gains {pct(out['gain'])}.\n"
            f"- With common-mode harmonics three times the hysteresis, plus noise "
            f"(`Calibration.CommonModeHarmonicsThreeTimesTheHysteresisDoNotLeak`, at least "
            f"85%): {pct(cm['gain_output'])} output-fed (feed-output) and "
            f"{pct(cm['gain_reference'])} reference-fed (inverse).")


def known_answer(xmrsim):
    m = measured(xmrsim, "compensator_test",
                 "WholeSweepFit.RecoversAKnownModelUnderHarmonicsOfOneAndTwoPeriods")
    return (f"`WholeSweepFit.RecoversAKnownModelUnderHarmonicsOfOneAndTwoPeriods`: 4 equidistant "
            f"domains with L = 24 deg, common-mode harmonics of 360 and 720 deg five times the "
            f"loop's width, and noise. L comes back as {m['length_deg']:.3f} deg (the test allows "
            f"0.5 deg) and every weight within {pct(m['worst_relative_weight_error'])} (it allows "
            f"10%). A common mode of one period cannot follow the 720 deg harmonic: it leaves an "
            f"rms residual of {m['fit_rms_one_period_deg']:.2f} deg against "
            f"{m['fit_rms_deg']:.4f} deg (the test asks for 3 times or more).")


def held_out_veto(xmrsim):
    m = measured(xmrsim, "scenario_test",
                 "Pipeline.HeldOutMotionVetoesAModelThatItsOwnSweepWouldPass")
    return (f"Measured by `Pipeline.HeldOutMotionVetoesAModelThatItsOwnSweepWouldPass` (50 um x "
            f"20 nm edge-domain strips, ends ignored, at 0.2 mm): HME {m['hme_before_deg']:.4f} "
            f"deg, suitability spread {pct(m['suitability_spread'])}; the model gains "
            f"{pct(m['self_check_gain'])} on its own sweep (the test asks for the 15% that "
            f"passes the self-check) and {pct(m['held_out_gain'])} on the held-out half of the "
            f"validation run (the test asks for a loss), so it is vetoed.")


def position_order(xmrsim):
    m = measured(xmrsim, "compensator_test", "PositionModel.HigherOrdersFollowAFourfoldRipple")
    return (f"`PositionModel.HigherOrdersFollowAFourfoldRipple`: a hysteresis whose width "
            f"ripples by +-50% four times a period. At K = 4 the fit recovers a4 = "
            f"{m['a4']:.3f} (truth 0.5) and gains {pct(m['gain_order_4'])} on a validation run, "
            f"against {pct(m['gain_order_2'])} at K = 2 (the test asks for 10 points more).")


FOREIGN = [("preisach_gaussian", "Preisach model of 2,100 relays, Gaussian density over "
            "half-width and centre"),
           ("preisach_lorentzian", "the same with a Lorentzian density"),
           ("bouc_wen", "Bouc-Wen (rate-independent, n = 1), a leading loop"),
           ("jiles_atherton", "Jiles-Atherton (Ms 1, a 8, k 6, alpha 0.002, c 0.2)"),
           ("play", "play operators with noise, a slow drift of the output and stops")]


def foreign(xmrsim):
    m = measured(xmrsim, "cli_test", "Commands.ForeignHysteresisIsCompensatedOrRefusedNeverMadeWorse")
    lines = ["| log | self-check on the sweep | held-out log | handed out | independent log |",
             "|---|---|---|---|---|"]
    for key, what in FOREIGN:
        cell = lambda name: pct(m[f"{key}_{name}"]) if f"{key}_{name}" in m else "-"
        given = ("yes, as a leading loop" if m[f"{key}_leading"] else "yes") \
            if m[f"{key}_compensable"] else "no: the identity"
        lines.append(f"| {what} | {cell('self_check_gain')} | {cell('held_out_gain')} | {given} "
                     f"| {cell('independent_gain')} |")
    return "\n".join(lines)


# docs/compensator.md, scheduled models: one sweep of amr_schedule over 1.0:2.6:17 mm.

@functools.lru_cache(maxsize=None)
def schedule_sweep(xmrsim, src):
    """amr_schedule over 1.0:2.6:17 mm: its rows by distance and tools/plot_schedule.py's table."""
    out, rows, _ = sweep(xmrsim, src, "amr_schedule", "scale.distance_mm=1.0:2.6:17")
    table = run("/usr/bin/python3", os.path.join(src, "tools", "plot_schedule.py"),
                os.path.join(out, "sweep.csv"), os.path.join(out, "sweep_scenario.yaml"), out)
    return by_distance(rows), table


def by_distance(rows):
    return {round(float(r["scale.distance_mm"]), 3): r for r in rows}


def schedule_why(xmrsim, src):
    rows, _ = schedule_sweep(xmrsim, src)
    g = {d: float(r["gain_nominal"]) for d, r in rows.items()}
    narrower = float(rows[1.8]["hme_before"]) / float(rows[1.3]["hme_before"])
    return (f"In `amr_schedule` the model calibrated at 1.8 mm gains {pct(g[1.8])} at 1.8 mm, "
            f"but {pct(g[1.6])} at 1.6 mm and {pct(g[1.3])} at 1.3 mm, where the hysteresis is "
            f"{narrower:.1f} times narrower and the model subtracts the full width.")


def schedule_field(xmrsim, src):
    rows, _ = schedule_sweep(xmrsim, src)
    f = {d: float(rows[d]["min_field"]) for d in (1.2, 1.8, 2.4)}
    h = {d: float(rows[d]["hme_before"]) for d in (1.2, 1.8, 2.4)}
    return (f"In `amr_schedule` the weakest field the film meets (sweep.csv's `min_field [mT]`) "
            f"is {f[1.2]:.3g}, {f[1.8]:.3g} and {f[2.4]:.3g} mT at 1.2, 1.8 and 2.4 mm, a factor "
            f"{f[1.8] / f[1.2]:.3f} and {f[2.4] / f[1.8]:.3f} per 0.6 mm against "
            f"exp(-pi 0.6 / 2) = {math.exp(-math.pi * 0.3):.3f}; HME before is {h[1.2]:.3g}, "
            f"{h[1.8]:.3g} and {h[2.4]:.3g} deg (x{h[1.8] / h[1.2]:.1f} and "
            f"x{h[2.4] / h[1.8]:.1f} per 0.6 mm).")


def schedule_linear(xmrsim, src):
    geo, _ = schedule_sweep(xmrsim, src)
    lin = by_distance(sweep(xmrsim, src, "amr_schedule", "scale.distance_mm=1.3:2.3:11",
                            "compensator.schedule.interpolation=linear")[1])
    between = [d for d in sorted(lin) if d not in (1.5, 1.8, 2.1)]
    diff = {d: float(lin[d]["gain_scheduled"]) - float(geo[d]["gain_scheduled"]) for d in between}
    worst = max(between, key=lambda d: abs(diff[d]))
    return (f"`--set compensator.schedule.interpolation=linear` over the same sweep between the "
            f"sets (1.3-2.3 mm): the linear rule's gain differs from the geometric one's by "
            f"{diff[worst] * 100:+.1f} points at most (at {worst:g} mm) and by "
            f"{sum(abs(v) for v in diff.values()) * 100 / len(diff):.1f} points on average.")


def schedule_limits(xmrsim, src):
    rows, _ = schedule_sweep(xmrsim, src)
    r = {d: (float(rows[d]["gain_scheduled"]), float(rows[d]["gain"])) for d in (1.0, 2.6)}
    inside = [float(rows[d]["min_field"]) for d in rows if 1.2 <= d <= 2.4]
    return (f"- *Outside the calibrated range* the end set compensates, and the gain falls "
            f"quickly with the distance from the range: {pct(r[1.0][0])} at 1.0 mm (in situ "
            f"{pct(r[1.0][1])}), {pct(r[2.6][0])} at 2.6 mm (in situ {pct(r[2.6][1])}).\n"
            f"- *The field channel's noise* moves the weights with it: its default 0.05 mT rms "
            f"is {pct(0.05 / max(inside))} to {pct(0.05 / min(inside))} of the "
            f"{min(inside):.2g}-{max(inside):.2g} mT the film meets over the calibrated range.")


def runout(xmrsim, src):
    j = run_json(xmrsim, os.path.join(src, "scenarios", "amr_runout_schedule.yaml"))
    s = j["schedule"]
    return ("| model | gain |\n|---|---|\n"
            f"| in situ (the paper's calibration) | `{j['status']}`: on a sweep whose distance "
            f"changes along it the error never settles into a plateau, and the paper's "
            f"suitability test finds the up-down difference varying by "
            f"{pct(j['suitability']['relative_spread'])} of its mean |\n"
            f"| the nominal model | {pct(s['gain_nominal'])} |\n"
            f"| the schedule, per sample from the field channel | **{pct(s['gain_scheduled'])}** |")


# docs/firmware.md: the fixed-point cores against double.

def fixed_point(xmrsim):
    m = measured(xmrsim, "compensator_test",
                 "FirmwareCore.FixedPointAgreesWithDoubleWithinATenThousandthOfThePeriod")
    return (f"`FirmwareCore.FixedPointAgreesWithDoubleWithinATenThousandthOfThePeriod`, on three "
            f"trajectories of {m['samples'] / 1000:.0f}k samples with reversals and ten turns: "
            f"the worst error against double is {m['q32_worst_periods']:.2g} of the period in "
            f"q32 and {m['q16_worst_periods']:.2g} in q16 (the test allows 1e-4).")


# docs/fitting.md: the refinement against the paper's calibration, held out.

def refinement(xmrsim, src):
    m = {}
    for test in ("Refine.ImprovesOnAContinuousPrandtlIshlinskiiDensity",
                 "Refine.ImprovesOnADuhemModel", "Refine.ImprovesOnTheSimulatedTmrScenario"):
        m.update(measured(xmrsim, "fitting_test", test))
    j = run_json(xmrsim, os.path.join(src, "scenarios", "tmr_refined.yaml"))
    r = j["refinement"]
    row = lambda what, key: (f"- {what}: {pct(m[key + '_paper_gain'])} -> "
                             f"{pct(m[key + '_refined_gain'])}")
    return "\n".join([
        row("a continuous Prandtl-Ishlinskii density (`Refine.ImprovesOnAContinuousPrandtl"
            "IshlinskiiDensity`, refined above the paper's)", "pi_density"),
        row("a Duhem model (`Refine.ImprovesOnADuhemModel`, refined above the paper's)", "duhem"),
        row("tmr_default's disc without wall motion (`Refine.ImprovesOnTheSimulatedTmrScenario`, "
            "refined above the paper's)", "no_walls"),
        row("tmr_default with its rim's walls (the same test; the rim reverses at asin(H_p/H) "
            "past its hard axis wherever it points, a loop the paper's model already fits, and "
            "the selection keeps whichever is better held out)", "walls"),
        f"- the tmr_refined scenario (`xmrsim run scenarios/tmr_refined.yaml`): "
        f"{pct(r['paper_gain'])} -> {pct(j['gain'])} ({r['chose']}, N = {r['domains']})",
        "",
        "A known model perturbed by 6-20% is recovered to 1e-6 of each lag and weight "
        "(`Refine.RecoversLagsAndWeightsFromAPerturbedStart`)."])


# docs/pipeline.md: the working range, the bridge layouts and the suitability spread.

@functools.lru_cache(maxsize=None)
def run_json(xmrsim, scenario, *sets):
    args = [xmrsim, "-q", "run", scenario, "--json"]
    for kv in sets:
        args += ["--set", kv]
    return json.loads(run(*args))


def distance_grid(xmrsim, src):  # amr_distance_sweep to beyond its working range
    return sweep(xmrsim, src, "amr_distance_sweep", "scale.distance_mm=0.2:3.0:15")


def range_line(xmrsim, src):
    _, _, out = distance_grid(xmrsim, src)
    line = next(l for l in out.split("\n") if l.startswith("working range along"))
    return ("```text\n$ ./build/xmrsim sweep scenarios/amr_distance_sweep.yaml --set "
            "scale.distance_mm=0.2:3.0:15 -o DIR\n...\n" + line + "\n```")


def working_range(xmrsim, src):
    _, rows, _ = distance_grid(xmrsim, src)
    lines = ["| distance | smallest amplitude ratio | HME before | weakest field | status |",
             "|---|---|---|---|---|"]
    for r in rows:
        d = float(r["scale.distance_mm"])
        if round(d, 3) not in (0.2, 0.4, 1.4, 2.4, 2.6, 2.8, 3.0):
            continue
        a, f = float(r["min_amplitude_ratio"]), float(r["min_field"])
        flags = [n for n, bad in (("the amplitude", a < 0.5), ("the field", f < 1.0)) if bad]
        status = ("flagged by both" if len(flags) == 2 else f"flagged by {flags[0]}" if flags
                  else r["status"])
        lines.append(f"| {d:g} mm | {a:.3f} | {float(r['hme_before']):.3g} deg | {f:.3g} mT "
                     f"| {status} |")
    return "\n".join(lines)


def relative_amplitude(xmrsim, src):
    rows = [("amr_default at 1.3 mm", run_json(xmrsim, os.path.join(src, "scenarios",
                                                                      "amr_default.yaml"))),
            ("amr_edge_strip at 2.8 mm",
             run_json(xmrsim, os.path.join(src, "scenarios", "amr_edge_strip.yaml"),
                      "scale.distance_mm=2.8"))]
    lines = ["| run | against the calibrated median | against a saturated film's (lowest) |",
             "|---|---|---|"]
    for name, j in rows:
        w = j["working_range"]
        lo, hi = w["amplitude_over_calibrated"]["min"], w["amplitude_over_calibrated"]["max"]
        verdict = "inside" if 0.6 <= lo and hi <= 1.2 else "outside"
        lines.append(f"| {name} | {lo:.3f}-{hi:.3f} ({verdict} 60-120%) | "
                     f"{w['min_amplitude_ratio']:.3f} |")
    return "\n".join(lines)


def layouts(xmrsim, src):
    lines = ["| scenario | orientation: HME before -> after, gain | position |", "|---|---|---|"]
    for name in ("amr_default", "tmr_default"):
        path = os.path.join(src, "scenarios", name + ".yaml")
        cells = []
        for layout in ((), ("bridge.layout=position",)):  # orientation is the default
            j = run_json(xmrsim, path, *layout)
            cells.append(f"{j['hme_before']:.3f} -> {j['hme_after']:.3f} deg, {pct(j['gain'])}, "
                         f"vector length {j['working_range']['min_amplitude_ratio']:.2f}")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    _, rows, _ = sweep(xmrsim, src, "tmr_default", "scale.distance_mm=0.2:0.8:13",
                       "bridge.layout=position")
    ok = [r for r in rows if r["status"] != "field_too_weak"]
    h = [float(r["hme_before"]) for r in ok]
    rising = all(b > a for a, b in zip(h, h[1:]))
    g = [float(r["gain"]) for r in ok]
    return ("\n".join(lines) + "\n\n" +
            f"Swept over 0.2-0.8 mm (13 points) with the position layout, tmr_default's HME "
            f"{'rises monotonically' if rising else 'does not rise monotonically'} from "
            f"{h[0]:.2g} deg (0.2 mm) to {float(ok[-1]['hme_before']):.3g} deg at "
            f"{float(ok[-1]['scale.distance_mm']):g} mm, the last point inside the working "
            f"range; {len(rows) - len(ok)} points beyond it are flagged, and the gain inside is "
            f"{pct(min(g))} to {pct(max(g))}.")


def suitability(xmrsim, src):
    j = {n: run_json(xmrsim, os.path.join(src, "scenarios", n + ".yaml"))
         for n in ("amr_default", "amr_edge_strip", "tmr_default")}
    sp = {n: pct(v["suitability"]["relative_spread"]) for n, v in j.items()}
    return (f"The report's `suitability.relative_spread` (the paper's test) measures this: "
            f"{sp['amr_default']} on amr_default (gain {pct(j['amr_default']['gain'])}; "
            f"amr_edge_strip, whose position model follows the ripple, "
            f"{sp['amr_edge_strip']} and gain {pct(j['amr_edge_strip']['gain'])}) against "
            f"{sp['tmr_default']} on tmr_default (gain {pct(j['tmr_default']['gain'])}).")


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
        "docs/compensator.md": {
            "modes": lambda: modes(xmrsim),
            "known-answer": lambda: known_answer(xmrsim),
            "distance-sweep": lambda: distance_sweep(xmrsim, src),
            "held-out-veto": lambda: held_out_veto(xmrsim),
            "position-order": lambda: position_order(xmrsim),
            "foreign": lambda: foreign(xmrsim),
            "schedule-why": lambda: schedule_why(xmrsim, src),
            "schedule-field": lambda: schedule_field(xmrsim, src),
            "schedule-linear": lambda: schedule_linear(xmrsim, src),
            "schedule-table": lambda: schedule_table(xmrsim, src),
            "runout": lambda: runout(xmrsim, src),
            "schedule-limits": lambda: schedule_limits(xmrsim, src)},
        "docs/firmware.md": {"fixed-point": lambda: fixed_point(xmrsim)},
        "docs/fitting.md": {"refinement": lambda: refinement(xmrsim, src)},
        "docs/pipeline.md": {"working-range": lambda: working_range(xmrsim, src),
                             "relative-amplitude": lambda: relative_amplitude(xmrsim, src),
                             "layouts": lambda: layouts(xmrsim, src),
                             "suitability": lambda: suitability(xmrsim, src)},
        "docs/sweeps.md": {"range-line": lambda: range_line(xmrsim, src),
                           "lot": lambda: lot(xmrsim, src)},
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
