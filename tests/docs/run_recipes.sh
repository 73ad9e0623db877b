#!/usr/bin/env bash
# Runs the code blocks of docs/using_data.md on a fresh `xmrsim run` output: the ```python
# block with Debian's python3 (h5py, matplotlib), the ```octave block where octave is installed.
# usage: run_recipes.sh XMRSIM DOC.md      exit 77 (skipped) when h5py is missing
set -euo pipefail
xmrsim=$1
doc=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
/usr/bin/python3 -c 'import h5py, matplotlib, xarray, h5netcdf' 2>/dev/null ||
  { echo "no h5py/matplotlib/xarray/h5netcdf"; exit 77; }
"$xmrsim" run -o "$work" --quiet > /dev/null
extract() {  # the body of the first ```$1 block
  awk -v tag="$1" '$0 == "```" tag {on = 1; next} on && $0 == "```" {exit} on {print}' "$doc"
}
extract python > "$work/recipe.py"
[ -s "$work/recipe.py" ] || { echo "no python block in $doc"; exit 1; }
(cd "$work" && /usr/bin/python3 recipe.py)
test -s "$work/error_vs_time.png"
# Every HDF5 file the CLI writes opens in xarray as it is: simulate's too.
"$xmrsim" simulate "$(dirname "$0")/../../scenarios/tmr_default.yaml" -q -o "$work/sim.h5" > /dev/null
/usr/bin/python3 - "$work/sim.h5" "$work/dataset.h5" << 'EOF'
import sys
import xarray as xr
for path in sys.argv[1:]:
    for group in ("calibration", "validation"):
        ds = xr.open_dataset(path, group=group, engine="h5netcdf")
        for name, v in ds.variables.items():
            assert all(d in ds.coords or d == "time" for d in v.dims), (path, name, v.dims)
        assert ds["magnetization_angle"].dims == ("time", "film"), path
        assert list(ds["component"].values) == ["x", "y", "z"], path
        print(path, group, dict(ds.sizes))
EOF
if command -v octave > /dev/null; then
  extract octave > "$work/recipe.m"
  (cd "$work" && octave --no-gui --quiet recipe.m)
else
  echo "octave not installed: the Octave block was not run"
fi
