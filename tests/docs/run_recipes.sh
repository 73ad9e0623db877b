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
# Every HDF5 file the CLI writes opens in xarray as it is: simulate's, run's and compensate's
# (from that HDF5 file, and from a CSV log with and without a time column). sweep writes CSV only.
"$xmrsim" simulate "$(dirname "$0")/../../scenarios/tmr_default.yaml" -q -o "$work/sim.h5" > /dev/null
"$xmrsim" calibrate "$work/sim.h5" -o "$work/p.json" > /dev/null
"$xmrsim" compensate "$work/sim.h5" --params "$work/p.json" -o "$work/comp.h5" > /dev/null
/usr/bin/python3 - "$work" << 'EOF'
import sys
import h5py
import numpy as np
with h5py.File(f"{sys.argv[1]}/sim.h5") as f:
    v = f["validation"]
    t, x, y = v["time"][...], v["x"][...], v["y"][...]
np.savetxt(f"{sys.argv[1]}/log.csv", np.column_stack([t, x, y]), delimiter=",",
           header="time [s],x [deg],y [deg]", comments="")
np.savetxt(f"{sys.argv[1]}/xy.csv", np.column_stack([x, y]), delimiter=",", header="x,y",
           comments="")
EOF
"$xmrsim" compensate "$work/log.csv" --params "$work/p.json" -o "$work/comp_csv.h5" > /dev/null
"$xmrsim" compensate "$work/xy.csv" --params "$work/p.json" -o "$work/comp_xy.h5" > /dev/null
/usr/bin/python3 - "$work" << 'EOF'
import sys
import xarray as xr
work = sys.argv[1]
def labelled(path, group):
    ds = xr.open_dataset(f"{work}/{path}", group=group, engine="h5netcdf")
    for name, v in ds.variables.items():
        assert all(d in ds.coords for d in v.dims), (path, name, v.dims)
        assert name in ds.coords or v.attrs.get("units") is not None, (path, name)
    print(path, group, dict(ds.sizes))
    return ds
for path in ("sim.h5", "dataset.h5", "comp.h5"):
    for group in ("calibration", "validation"):
        ds = labelled(path, group)
        assert ds["magnetization_angle"].dims == ("time", "film"), path
        assert list(ds["component"].values) == ["x", "y", "z"], path
comp, sim = labelled("comp.h5", "validation"), labelled("sim.h5", "validation")
assert set(sim.variables) | {"y_comp", "e_hat"} == set(comp.variables)
assert comp["y_comp"].attrs["units"] == "deg"
assert labelled("comp_csv.h5", "validation")["y_comp"].dims == ("time",)
assert labelled("comp_xy.h5", "validation")["y_comp"].dims == ("sample",)
EOF
if command -v octave > /dev/null; then
  extract octave > "$work/recipe.m"
  (cd "$work" && octave --no-gui --quiet recipe.m)
else
  echo "octave not installed: the Octave block was not run"
fi
