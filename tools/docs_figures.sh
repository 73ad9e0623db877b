#!/usr/bin/env bash
# Every figure of the documentation (docs/figures/), regenerated from the shipped scenarios:
#   amr_default_calibration.png, amr_default_before_after.png   `xmrsim run` (tools/plot_run.py)
#   hme_vs_distance.png     the distance sweeps of tools/distance_figure.sh (plot_distance.py)
#   amr_schedule_gain.png   the amr_schedule sweep of docs/compensator.md (plot_schedule.py)
#   amr_lot_gain_vs_hme.png the 200-sensor lot of docs/sweeps.md (plot_lot.py)
# About five minutes on 2 cores. usage: tools/docs_figures.sh XMRSIM [OUT_DIR=docs/figures]
set -euo pipefail
X=$(realpath "$1")
SRC=$(cd "$(dirname "$0")/.." && pwd)
OUT=${2:-$SRC/docs/figures}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$OUT"
"$X" -q run -o "$work/run"
cp "$work/run/calibration.png" "$OUT/amr_default_calibration.png"
cp "$work/run/error_vs_position.png" "$OUT/amr_default_before_after.png"
bash "$SRC/tools/distance_figure.sh" "$X" "$work/distance"
cp "$work/distance/hme_vs_distance.png" "$OUT/"
"$X" -q sweep "$SRC/scenarios/amr_schedule.yaml" --set scale.distance_mm=1.0:2.6:17 -j 2 \
  -o "$work/schedule"
cp "$work/schedule/schedule_gain.png" "$OUT/amr_schedule_gain.png"
# The lot of docs/sweeps.md (its command is tools/doc_numbers.py's, in one place).
/usr/bin/python3 "$SRC/tools/doc_numbers.py" "$X" "$SRC" --lot "$work/lot"
cp "$work/lot/lot_gain_vs_hme.png" "$OUT/amr_lot_gain_vs_hme.png"
ls -l "$OUT"
