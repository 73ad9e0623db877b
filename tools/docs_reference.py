#!/usr/bin/env python3
"""The generated parts of the reference (docs/reference/), from the program itself:

  cli.md            every subcommand's --help
  scenario_keys.md  the unit, accepted values and default cells of every row, from
                    `xmrsim keys --json` (the schema in sim/scenario.cc); every key must have a
                    row and every row's keys must exist
  hdf5.md           the datasets, shapes, units and descriptions of a simulated file (h5py)
  cpp_api.md        the installed headers (every .h of a library folder) with their opening
                    comment, each linked to its page in cpp/
  cpp/FOLDER.md     every header of a library folder in full (wholly generated)

A generated part sits between `<!-- generated: NAME -->` and `<!-- end generated -->`. With
--check nothing is written: the command exits 1 naming every part that differs, every key
without a row and every row naming an unknown key.

usage: docs_reference.py XMRSIM SOURCE_DIR [--check]
"""
import glob
import json
import os
import re
import subprocess
import sys
import tempfile

import doc_parts  # tools/: the generated parts of a page

LIBRARY_FOLDERS = ["common", "compensator", "compensator/batch", "scale", "sensor", "dynamics",
                   "fitting", "sim", "io"]


def run(*args):
    return subprocess.run(list(args), capture_output=True, text=True, check=True).stdout


def cli_part(xmrsim):
    top = run(xmrsim, "--help")
    names = re.findall(r"^  ([a-z][a-z-]+)\s{2,}\S", top.split("Subcommands:")[1], re.M)
    out = ["The program's own `--help`, for `xmrsim` and each subcommand.", "",
           "```text", top.replace(xmrsim, "xmrsim").rstrip(), "```", ""]
    for name in names:
        text = run(xmrsim, name, "--help").replace(xmrsim, "xmrsim").rstrip()
        out += [f"## xmrsim {name}", "", "```text", text, "```", ""]
    return "\n".join(out), names


def key_rows(xmrsim, text, path, problems):
    """Rewrites the unit, accepts and default cells of the key table; checks its coverage."""
    schema = {k["key"]: k for k in json.loads(run(xmrsim, "keys", "--json"))}
    row = re.compile(r"^\| ((?:`[^`]+`(?:, )?)+) \|([^|]*)\|([^|]*)\|([^|]*)\| (.*) \|$")
    seen, out = set(), []
    for line in text.split("\n"):
        m = row.match(line)
        if not m:
            out.append(line)
            continue
        keys, parent = [], ""
        for k in re.findall(r"`([^`]+)`", m.group(1)):
            if k.startswith("."):
                k = parent + k
            parent = k.rsplit(".", 1)[0] if "." in k else ""
            keys.append(k)
        unknown = [k for k in keys if k not in schema]
        if unknown:
            problems.append(f"{path}: the row of {', '.join(unknown)} names no key of the schema")
            out.append(line)
            continue
        seen.update(keys)
        unit = ", ".join(schema[k]["unit"] or "-" for k in keys)
        accepts = "; ".join(schema[k]["accepts"] for k in keys)
        default = ", ".join(schema[k]["default"].strip("'") or "-" for k in keys)  # - = none
        out.append(f"| {m.group(1)} | {unit} | {accepts} | {default} | {m.group(5)} |")
    for k in schema:
        if k not in seen:
            problems.append(f"{path}: the scenario key {k} has no row (add one with its meaning)")
    return "\n".join(out)


def hdf5_part(xmrsim):
    import h5py  # python3-h5py
    with tempfile.TemporaryDirectory() as work:
        scenario = os.path.join(work, "s.yaml")
        with open(scenario, "w") as f:  # a short run: the layout, not the physics
            f.write("motion:\n  calibration:\n    span_periods: 1\n    step_deg: 30\n"
                    "  validation:\n    span_periods: 1\n    step_deg: 30\n    moves: 2\n"
                    "    min_move_deg: 60\n")
        out = os.path.join(work, "d.h5")
        run(xmrsim, "-q", "simulate", scenario, "-o", out)
        rows = ["| dataset | shape | units | description |", "|---|---|---|---|"]
        with h5py.File(out, "r") as f:
            group = f["validation"]
            for name, d in group.items():
                shape = " x ".join(["n"] + [str(s) for s in d.shape[1:]]) if d.shape else "1"
                if d.shape and d.shape[0] < 5:
                    shape = " x ".join(str(s) for s in d.shape)
                units = d.attrs.get("units", b"")
                desc = d.attrs.get("description", b"")
                units = units.decode() if isinstance(units, bytes) else str(units)
                desc = desc.decode() if isinstance(desc, bytes) else str(desc)
                rows.append(f"| `{name}` | {shape} | {units} | {desc.replace('|', '/')} |")
            attrs = ", ".join(f"`{a}`" for a in f.attrs)
            groups = ", ".join(f"`/{g}`" for g in f)
    return "\n".join([f"Groups: {groups}. Root attributes: {attrs}.", "",
                      "The datasets of each group (here `/validation`; n samples):", ""] + rows)


def folder_page(folder):
    return folder.replace("/", "_")


def anchor(folder, name):  # MyST's anchor of the heading "xmrsim/FOLDER/NAME"
    return re.sub(r"[^a-z0-9_ -]", "", f"xmrsim/{folder}/{name}".lower()).replace(" ", "-")


def cpp_pages(src):
    """{file name: text} of docs/reference/cpp/: one page per library folder, each installed
    header in full (its comments are the reference of its types and functions)."""
    pages = {}
    for folder in LIBRARY_FOLDERS:
        headers = sorted(glob.glob(os.path.join(src, folder, "*.h")))
        if not headers:
            continue
        up = "../" * 3 + folder
        out = [f"# xmrsim/{folder}/", "",
               "<!-- Generated by tools/docs_reference.py from the installed headers; the test "
               "Docs.ReferenceIsCurrent fails when it is stale. -->", "",
               f"`find_package(xmrsim COMPONENTS {COMPONENT.get(folder, folder)})`, target "
               f"`xmr::{COMPONENT.get(folder, folder)}`"
               + (" (`sim/motion.h`: `xmr::motion`)." if folder == "sim" else "."), "",
               "[All headers](../cpp_api.md)", ""]
        for h in headers:
            name = os.path.basename(h)
            out += [f"## xmrsim/{folder}/{name}", "", f"```{{literalinclude}} {up}/{name}",
                    ":language: cpp", "```", ""]
        pages[folder_page(folder) + ".md"] = "\n".join(out)
    return pages


COMPONENT = {"compensator/batch": "compensator_batch"}


def cpp_part(src):
    out = []
    for folder in LIBRARY_FOLDERS:
        headers = sorted(glob.glob(os.path.join(src, folder, "*.h")))
        if not headers:
            continue
        out += [f"## xmrsim/{folder}/", "", "| header | what |", "|---|---|"]
        for h in headers:
            lines = open(h, encoding="utf-8").read().split("\n")
            comment, started = [], False
            for line in lines:
                s = line.strip()
                if s.startswith("#pragma") or (not started and (s == "" or s.startswith("#"))):
                    continue
                if s.startswith("//"):
                    started = True
                    comment.append(s[2:].strip())
                elif s.startswith("/*") and not started:
                    started = True
                    comment.append(s.strip("/* "))
                else:
                    break
            what = " ".join(comment).split(". ")[0].rstrip(".").replace("|", "/")
            name = os.path.basename(h)
            out.append(f"| [`<xmrsim/{folder}/{name}>`](cpp/{folder_page(folder)}.md#"
                       f"{anchor(folder, name)}) | {what or '-'} |")
        out.append("")
    out.append("`<xmrsim/common/version.h>` is generated at configure time (`xmr::kVersion`).")
    return "\n".join(out)


def main(xmrsim, src, check):
    xmrsim = os.path.abspath(xmrsim)
    ref = os.path.join(src, "docs", "reference")
    problems, changed = [], []
    cli, names = cli_part(xmrsim)
    parts = {"cli.md": [("cli", cli)], "hdf5.md": [("hdf5", hdf5_part(xmrsim))],
             "cpp_api.md": [("cpp-api", cpp_part(src))]}
    for page, items in parts.items():
        path = os.path.join(ref, page)
        text = open(path).read()
        new = text
        for name, body in items:
            new = doc_parts.replace(new, name, body, path)
        if page == "cli.md":
            for n in names:
                if f"## xmrsim {n}" not in new:
                    problems.append(f"{path}: no section for the subcommand {n}")
        if new != text:
            changed.append(path)
            if not check:
                open(path, "w").write(new)
    cpp = os.path.join(ref, "cpp")
    pages = cpp_pages(src)
    for old in sorted(glob.glob(os.path.join(cpp, "*.md"))):
        if os.path.basename(old) not in pages:
            changed.append(old)
            if not check:
                os.remove(old)
    for name, body in pages.items():
        path = os.path.join(cpp, name)
        if not os.path.exists(path) or open(path).read() != body:
            changed.append(path)
            if not check:
                os.makedirs(cpp, exist_ok=True)
                open(path, "w").write(body)
    path = os.path.join(ref, "scenario_keys.md")
    text = open(path).read()
    new = key_rows(xmrsim, text, path, problems)
    if new != text:
        changed.append(path)
        if not check:
            open(path, "w").write(new)
    for p in problems:
        print(p, file=sys.stderr)
    if check:
        for c in changed:
            print(f"{c}: out of date; run tools/docs_reference.py build/xmrsim .", file=sys.stderr)
        return 1 if changed or problems else 0
    for c in changed:
        print("wrote", c)
    return 1 if problems else 0


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--check"]
    if len(args) != 2:
        sys.exit(__doc__)
    sys.exit(main(args[0], args[1], "--check" in sys.argv))
