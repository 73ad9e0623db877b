#!/usr/bin/python3
"""Runs every fenced code block of a Markdown page, in order, in one empty folder: ```python
blocks in one shared namespace, ```sh blocks with bash (-euo pipefail) with the built xmrsim
first on PATH. Blocks of output (```text, ```json, ```pycon: the API reference's doctests,
which tests/python run) are not programs. A block that cannot run here is marked by the line
`<!-- not run: REASON -->` just before it; a mark without a reason fails.

The folder holds what a reader in the clone's folder has: `build/xmrsim` (the built binary),
`build/python` (the built module, when there is one), `build/include` (the headers as installed)
and `scenarios/`, so that commands run as written.

usage: run_code_blocks.py DOC.md XMRSIM_BINARY   (PYTHONPATH at the built package)
"""
import os
import re
import subprocess
import sys
import tempfile

RUN = {"python", "sh"}
OUTPUT = {"text", "json", "pycon", "yaml", "csv", "c", "cmake", "octave"}


def blocks(text):
    lines = text.splitlines()
    i, skip = 0, None
    while i < len(lines):
        m = re.fullmatch(r"<!-- not run: (.*) -->", lines[i].strip())
        if lines[i].strip().startswith("<!-- not run"):
            if not m or not m.group(1).strip():
                sys.exit(f"line {i + 1}: a 'not run' mark without its reason")
            skip = m.group(1)
        fence = re.fullmatch(r"```(\w*)", lines[i])
        if fence:
            lang, start = fence.group(1), i + 1
            i += 1
            while i < len(lines) and lines[i] != "```":
                i += 1
            yield lang, start, "\n".join(lines[start:i]), skip
            skip = None
        i += 1


def main(doc, xmrsim):
    xmrsim = os.path.abspath(xmrsim)
    text = open(doc).read()
    env = dict(os.environ, PATH=os.path.dirname(os.path.abspath(xmrsim)) + os.pathsep +
               os.environ["PATH"])
    os.environ["PATH"] = env["PATH"]  # python blocks' subprocesses find xmrsim too
    ran, skipped = 0, []
    namespace = {"__name__": "__main__"}
    root = os.path.dirname(os.path.abspath(doc))
    while root != "/" and not os.path.isdir(os.path.join(root, "scenarios")):
        root = os.path.dirname(root)
    with tempfile.TemporaryDirectory() as work:
        os.chdir(work)
        os.mkdir("build")
        os.symlink(os.path.abspath(xmrsim), os.path.join("build", "xmrsim"))
        for sub in ("python", "include"):  # the module; the headers as installed
            if os.path.isdir(os.path.join(os.path.dirname(xmrsim), sub)):
                os.symlink(os.path.join(os.path.dirname(xmrsim), sub), os.path.join("build", sub))
        os.symlink(os.path.join(root, "scenarios"), "scenarios")
        for lang, line, code, skip in blocks(text):
            if lang not in RUN | OUTPUT:
                sys.exit(f"{doc}:{line}: a ```{lang or '(no language)'} block; expected one of "
                         f"{sorted(RUN | OUTPUT)}")
            if lang not in RUN:
                continue
            if skip:
                skipped.append(f"{doc}:{line}: {skip}")
                continue
            print(f"--- {doc}:{line} ({lang})", flush=True)
            if lang == "python":
                exec(compile(code, f"{doc}:{line}", "exec"), namespace)
            else:
                r = subprocess.run(["bash", "-euo", "pipefail", "-c", code], env=env)
                if r.returncode != 0:
                    sys.exit(f"{doc}:{line}: the sh block exited with {r.returncode}")
            ran += 1
    for s in skipped:
        print("not run:", s)
    if ran == 0:
        sys.exit(f"{doc}: no code block ran")
    print(f"{doc}: {ran} blocks ran, {len(skipped)} marked not run")


if __name__ == "__main__":
    main(*sys.argv[1:3])
