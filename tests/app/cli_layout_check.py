#!/usr/bin/env python3
"""The command line's layout: main.cc is a short dispatcher, and every subcommand's options are
registered beside its implementation.

Usage: cli_layout_check.py XMRSIM SOURCE_DIR

Checks, against the built program's own --help:
  - app/main.cc's main() is at most 60 lines and registers no option or subcommand itself;
  - every subcommand `xmrsim --help` lists is added in app/<name>.cc (export-c: export_c.cc),
    which also holds its Run function, and app/cli.h's kCommands lists its Add function;
  - every option its --help lists (but CLI11's own --help) is spelled in that file, or in app/cli.cc (the option groups
    several subcommands share) or app/main.cc (the global -h, -q, -v).
"""
import re
import subprocess
import sys
from pathlib import Path

MAX_MAIN_LINES = 60


def help_text(xmrsim, *args):
    return subprocess.run([xmrsim, *args, "--help"], capture_output=True, text=True,
                          check=True).stdout


def main_body_lines(source):
    lines = source.splitlines()
    start = next(i for i, l in enumerate(lines) if l.startswith("int main("))
    end = next(i for i in range(start, len(lines)) if lines[i] == "}")
    return lines[start:end + 1]


def main():
    xmrsim, root = sys.argv[1], Path(sys.argv[2])
    app = root / "app"
    failures = []
    checked = 0
    main_cc = (app / "main.cc").read_text()
    body = main_body_lines(main_cc)
    if len(body) > MAX_MAIN_LINES:
        failures.append(f"app/main.cc: main() is {len(body)} lines; expected at most "
                        f"{MAX_MAIN_LINES} (a dispatcher)")
    for word in ("add_option(", "add_subcommand("):
        if any(word in line for line in body):
            failures.append(f"app/main.cc: main() calls {word}...); a subcommand's options "
                            "belong in its own file")
    shared = (app / "cli.cc").read_text() + main_cc
    table = (app / "cli.h").read_text()
    top = help_text(xmrsim)
    subcommands = re.findall(r"^  ([a-z][a-z-]+)\s{2,}\S", top.split("Subcommands:")[1], re.M)
    if len(subcommands) < 8:
        failures.append(f"xmrsim --help lists {len(subcommands)} subcommands: {subcommands}")
    for name in subcommands:
        path = app / (name.replace("-", "_") + ".cc")
        if not path.exists():
            failures.append(f"{name}: no {path.relative_to(root)}")
            continue
        own = path.read_text()
        if not re.search(r'add_subcommand\(\s*"' + re.escape(name) + '"', own):
            failures.append(f"{name}: {path.relative_to(root)} does not add the subcommand")
        if not re.search(r"^int Run\w*\(", own, re.M):
            failures.append(f"{name}: {path.relative_to(root)} has no Run function")
        adder = re.search(r"^Command (Add\w+Command)\(CLI::App& app\)", own, re.M)
        if not adder or adder.group(1) not in table.split("kCommands")[1]:
            failures.append(f"{name}: its Add...Command is not in app/cli.h's kCommands")
        # The option column of --help (CLI11 adds --help itself).
        options = set(re.findall(r"^\s+(?:-\w,)?(--[a-z][a-z0-9-]*)", help_text(xmrsim, name),
                                 re.M)) - {"--help"}
        checked += len(options)
        for option in sorted(options):
            spelled = re.compile(r'[",]' + re.escape(option) + r'[",]')
            if spelled.search(own):
                continue
            if spelled.search(shared):
                continue
            failures.append(f"{name}: option {option} is registered neither in "
                            f"{path.relative_to(root)} nor in the shared app/cli.cc, app/main.cc")
    if checked < 60:
        failures.append(f"only {checked} options found in the subcommands' --help")
    print(f"{len(subcommands)} subcommands, {checked} options, main() {len(body)} lines, "
          f"{len(failures)} failures")
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
