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
# The lot's command, as scenarios/amr_lot.yaml and docs/sweeps.md give it.
"$X" -q sweep "$SRC/scenarios/amr_lot.yaml" -j 2 -o "$work/lot" --count 200 --seed 2018 \
  --sample 'scale.distance_mm=normal(1.3,0.15)' --sample 'film.width_um=normal(20,0.3)' \
  --sample 'film.thickness_nm=normal(30,1)' --sample 'film.hk_median_mT=lognormal(0.5,0.1)' \
  --sample 'film.hk_sigma=uniform(0.2,0.4)' --sample 'film.easy_axis_mean_deg=normal(0,1)' \
  --sample 'scale.pitch_sigma_um=uniform(0,2)' \
  --sample 'electronics.offset_a_mV=normal(0,3)' --sample 'electronics.offset_b_mV=normal(0,3)' \
  --sample 'electronics.gain_mismatch=normal(0,0.01)' --sample 'electronics.phase_error_deg=normal(0,0.5)'
cp "$work/lot/lot_gain_vs_hme.png" "$OUT/amr_lot_gain_vs_hme.png"
ls -l "$OUT"
