#!/usr/bin/env bash
# Runs the ```python block of docs/python.md in an empty folder; it must write its figure.
# usage: run_python_example.sh DOC.md   (PYTHONPATH at the built module)
set -euo pipefail
doc=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
awk '$0 == "```python" {on = 1; next} on && $0 == "```" {exit} on {print}' "$doc" > "$work/example.py"
[ -s "$work/example.py" ] || { echo "no python block in $doc"; exit 1; }
(cd "$work" && /usr/bin/python3 example.py)
test -s "$work/before_after.png"
