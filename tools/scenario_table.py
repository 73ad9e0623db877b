#!/usr/bin/env python3
"""The scenario table of docs/reference/scenarios.md from the shipped scenarios' golden results
(tests/regression/golden.json, made by tools/regen_golden.py and asserted by the Golden tests):
rewrites the "HME before -> after" and "gain" cells of every row, so that the table's numbers are
the ones the tests check. With --check it changes nothing and exits 1 when a cell differs (or a
shipped scenario has no row), naming it.

usage: scenario_table.py SOURCE_DIR [--check]
"""
import glob
import json
import os
import re
import sys


def fmt_hme(x):
    return f"{x:#.3g}".rstrip(".")


def cells(g):
    hme = f"{fmt_hme(g['hme_before'])} -> {fmt_hme(g['hme_after'])}"
    gain = f"{100 * g['gain']:.0f}%"
    if "gain_scheduled" in g:
        gain += f" (in situ; scheduled {100 * g['gain_scheduled']:.0f}%, nominal " \
                f"{100 * g['gain_nominal']:.0f}%)"
    return hme, gain


def main(src, check):
    readme = os.path.join(src, "docs", "reference", "scenarios.md")
    with open(os.path.join(src, "tests", "regression", "golden.json")) as f:
        golden = json.load(f)["scenarios"]
    shipped = sorted(os.path.splitext(os.path.basename(p))[0]
                     for p in glob.glob(os.path.join(src, "scenarios", "*.yaml")))
    text = open(readme).read().split("\n")
    row = re.compile(r"^\| `([a-z0-9_]+)` \| (.*) \| ([^|]*) \| ([^|]*) \|$")
    seen, problems, out = set(), [], []
    for line in text:
        m = row.match(line)
        if m and m.group(1) in golden:
            name = m.group(1)
            seen.add(name)
            hme, gain = cells(golden[name])
            new = f"| `{name}` | {m.group(2)} | {hme} | {gain} |"
            if new != line:
                problems.append(f"docs/reference/scenarios.md: the row of {name} reads '{m.group(3).strip()}' and "
                                f"'{m.group(4).strip()}'; golden.json gives '{hme}' and '{gain}'")
            line = new
        out.append(line)
    for name in shipped:
        if name not in seen:
            problems.append(f"docs/reference/scenarios.md: no row for the shipped scenario {name}")
    if check:
        for p in problems:
            print(p, file=sys.stderr)
        return 1 if problems else 0
    for p in problems:
        if "no row" in p:
            print(p, file=sys.stderr)
    tmp = readme + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(out))
    os.replace(tmp, readme)
    return 0


if __name__ == "__main__":
    args = sys.argv[1:]
    check = "--check" in args
    args = [a for a in args if a != "--check"]
    if len(args) != 1:
        sys.exit(__doc__)
    sys.exit(main(args[0], check))
