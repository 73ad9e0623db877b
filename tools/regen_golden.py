#!/usr/bin/env python3
"""Regenerates tests/regression/golden.json from the shipped scenarios: `xmrsim run SCENARIO
--json` for each (HME before and after, gain; a schedule's nominal and scheduled gains), and the
distance study's HME before at the distances the Physics test reads. Run it only for a
deliberate physics change, and say why in the commit.

usage: regen_golden.py XMRSIM SOURCE_DIR [-j THREADS]
"""
import glob
import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

DISTANCES = ["0.2", "0.46", "0.72", "0.98", "1.24", "1.5", "2", "2.5"]


def run(xmrsim, args):
    out = subprocess.run([xmrsim, "run", *args, "--json", "-q"], check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out)


def main(xmrsim, src, threads=2):
    path = os.path.join(src, "tests", "regression", "golden.json")
    with open(path) as f:
        golden = json.load(f)
    names = sorted(os.path.splitext(os.path.basename(p))[0]
                   for p in glob.glob(os.path.join(src, "scenarios", "*.yaml")))

    def one(name):
        r = run(xmrsim, [os.path.join(src, "scenarios", name + ".yaml")])
        g = {"hme_before": r["hme_before"], "hme_after": r["hme_after"], "gain": r["gain"]}
        old = golden["scenarios"].get(name, {})
        if "paper_gain" in old and "refinement" in r:
            g["paper_gain"] = r["refinement"]["paper_gain"]
        s = r.get("schedule")
        if s:
            g["gain_nominal"] = s["gain_nominal"]
            g["gain_scheduled"] = s["gain_scheduled"]
        return name, g

    def at(d):
        r = run(xmrsim, [os.path.join(src, "scenarios", "amr_distance_sweep.yaml"),
                         "--set", "scale.distance_mm=" + d])
        return d, r["hme_before"]

    with ThreadPoolExecutor(threads) as pool:
        scen = dict(pool.map(one, names))
        dist = dict(pool.map(at, DISTANCES))
    golden["scenarios"] = scen
    golden["distance_sweep_hme_before"] = dist
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(golden, f, indent=2)
        f.write("\n")
    os.replace(tmp, path)
    for n, g in scen.items():
        print(f"{n}: HME {g['hme_before']:.4g} -> {g['hme_after']:.4g} deg, gain {g['gain']:.3f}")


if __name__ == "__main__":
    args = sys.argv[1:]
    threads = 2
    if "-j" in args:
        i = args.index("-j")
        threads = int(args[i + 1])
        del args[i:i + 2]
    if len(args) != 2:
        sys.exit(__doc__)
    main(args[0], args[1], threads)
