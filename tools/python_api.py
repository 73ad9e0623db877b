#!/usr/bin/python3
"""The Python API reference (docs/python_api.md) from the package's own docstrings and
signatures, so that it cannot drift from the code.

usage: PYTHONPATH=build/python tools/python_api.py OUT.md          write it
       PYTHONPATH=build/python tools/python_api.py --check OUT.md  exit 1 when OUT.md differs
"""
import inspect
import re
import sys

import xmrsim

SECTIONS = {"Parameters", "Returns", "Raises", "Attributes", "Examples"}


def render(doc):
    """A numpy-style docstring as Markdown: sections as headings, parameters as a list,
    examples as a pycon block."""
    lines = doc.splitlines()
    out, section, i = [], None, 0
    while i < len(lines):
        line = lines[i]
        if (line.strip() in SECTIONS and i + 1 < len(lines)
                and re.fullmatch(r"-{3,}", lines[i + 1].strip())):
            if section == "Examples":
                out.append("```")
            section = line.strip()
            out += ["", f"**{section}**", ""]
            if section == "Examples":
                out.append("```pycon")
            i += 2
            continue
        if section in ("Parameters", "Returns", "Raises", "Attributes"):
            if line and not line.startswith(" "):
                name, _, kind = line.partition(" : ")
                out.append(f"- `{name.strip()}`" + (f" ({kind.strip()})" if kind else ""))
            elif line.strip():
                out[-1] += " " + line.strip()
        elif section == "Examples":
            out.append(line)
        else:
            out.append(line)
        i += 1
    if section == "Examples":
        out.append("```")
    return "\n".join(out).strip() + "\n"


def signature(obj, name):
    try:
        return f"{name}{inspect.signature(obj)}"
    except (TypeError, ValueError):  # a compiled class: its first docstring line
        return name


def main(argv):
    check = argv[:1] == ["--check"]
    path = argv[-1]
    parts = ["# Python API reference", "",
             "Generated from the docstrings of the `xmrsim` package by `tools/python_api.py`",
             "(the test `Docs.PythonApiReferenceIsCurrent` fails when it is stale). The",
             "tutorial is [python.md](python.md).", ""]
    for name in xmrsim.__all__:
        if name == "__version__":
            continue
        obj = getattr(xmrsim, name)
        if inspect.isclass(obj):
            if issubclass(obj, Exception):
                parts += [f"## `{name}`", "", inspect.getdoc(obj) or
                          "Raised when a file cannot be read or written (an OSError).", ""]
                continue
            parts += [f"## class `{name}`", "", render(inspect.getdoc(obj) or "")]
            for m, raw in sorted(vars(obj).items()):
                if m.startswith("_") or isinstance(raw, property):
                    continue  # properties are listed under Attributes
                doc = inspect.getdoc(getattr(obj, m))
                if doc:
                    first = doc.splitlines()[0]
                    # pybind11's first line is the signature: it becomes the heading
                    sig = first if re.match(rf"{m}\(", first) else m
                    body = "\n".join(doc.splitlines()[1:]) if sig != m else doc
                    sig = re.sub(r"xmrsim\._core\.", "", sig)
                    parts += [f"### `{name}.{sig}`", "", render(body.strip())]
        else:
            parts += [f"## `{signature(obj, name)}`", "", render(inspect.getdoc(obj) or "")]
    text = "\n".join(parts).rstrip() + "\n"
    text = re.sub(r"\n{3,}", "\n\n", text)
    if check:
        old = open(path).read() if __import__("os").path.exists(path) else ""
        if old != text:
            sys.exit(f"{path} is stale: regenerate it with tools/python_api.py {path}")
        return
    with open(path, "w") as f:
        f.write(text)


if __name__ == "__main__":
    main(sys.argv[1:])
