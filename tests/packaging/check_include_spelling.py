#!/usr/bin/env python3
"""Every include of a project header is spelled as installed: "xmrsim/<folder>/<file>.h".

The modules compile with only build/include on their include path, so a header spelled without
the prefix fails there; tests and benchmarks also see the source root (for tests/support/), where
this check keeps the one spelling. Usage: check_include_spelling.py SOURCE_DIR
"""
import re
import subprocess
import sys

FOLDERS = "common|compensator|scale|sensor|dynamics|fitting|sim|io|app"
BARE = re.compile(r'#\s*include\s*(\\?["<])(' + FOLDERS + r')/')


def main():
    root = sys.argv[1]
    files = subprocess.run(["git", "-C", root, "ls-files", "*.h", "*.cc", "*.c", "*.in"],
                           capture_output=True, text=True, check=True).stdout.split()
    bad, prefixed = [], 0
    for name in files:
        with open(f"{root}/{name}", encoding="utf-8") as f:
            for number, line in enumerate(f, 1):
                if BARE.search(line):
                    bad.append(f"{name}:{number}: {line.strip()}")
                prefixed += len(re.findall(r'#\s*include\s*\\?["<]xmrsim/', line))
    print(f"{len(files)} files, {prefixed} includes spelled xmrsim/..., {len(bad)} without")
    for b in bad:
        print("FAIL:", b, '(expected "xmrsim/...")')
    return 1 if bad or prefixed < 100 else 0


if __name__ == "__main__":
    sys.exit(main())
