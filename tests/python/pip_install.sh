#!/usr/bin/env bash
# `pip install .` of the source tree into a fresh virtual environment (Debian's python3-venv,
# system site packages for numpy), offline, with the project's own CMake build in a fresh tree;
# then the installed package imports, reports the command line's version and compensates.
# usage: pip_install.sh SOURCE_DIR XMRSIM      exit 77 (skipped) without pip or venv
set -euo pipefail
src=$1
xmrsim=$2
{ /usr/bin/python3 -c 'import setuptools, wheel, venv' && /usr/bin/python3 -m pip --version; } > /dev/null 2>&1 ||
  { echo "no pip/setuptools/wheel/venv"; exit 77; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
/usr/bin/python3 -m venv --system-site-packages "$work/venv"
XMRSIM_CMAKE_BUILD_DIR="$work/cmake" CMAKE_BUILD_PARALLEL_LEVEL=2 \
  "$work/venv/bin/pip" install --no-build-isolation --no-index --quiet "$src"
cd "$work"  # not the source tree: the installed package, not python/xmrsim
got=$("$work/venv/bin/python" -c "import xmrsim; print(xmrsim.__version__)")
want=$("$xmrsim" --version | head -1 | awk '{print $2}')
echo "installed xmrsim $got; the command line says $want"
[ "$got" = "$want" ]
"$work/venv/bin/python" - << 'PY'
import pickle
import numpy as np
import xmrsim
assert "site-packages" in xmrsim.__file__, xmrsim.__file__
p = xmrsim.Params([5.0, 10.0], [0.01, 0.005])
assert pickle.loads(pickle.dumps(p)) == p
y_comp, e_hat = xmrsim.compensate(p, np.linspace(0.0, 300.0, 1000))
assert np.all(np.isfinite(y_comp)) and np.allclose(e_hat, np.linspace(0.0, 300.0, 1000) - y_comp)
print("the installed package compensates")
PY
