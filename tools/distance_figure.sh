#!/usr/bin/env bash
# docs/film.md's figure, HME against the sensing distance, from the shipped scenarios: the
# distance sweeps below, then tools/plot_distance.py beside the paper's Tables A1/A2.
# usage: tools/distance_figure.sh XMRSIM OUT_DIR      (writes OUT_DIR/hme_vs_distance.png)
set -euo pipefail
X=$1 OUT=$2
SRC=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$OUT"
sweep() {  # sweep NAME SCENARIO GRID [--set KEY=VALUE ...]
  local name=$1 scen=$2 grid=$3
  shift 3
  "$X" sweep "$SRC/scenarios/$scen.yaml" --set "scale.distance_mm=$grid" "$@" -j 2 -q --force \
    -o "$OUT/$name" > /dev/null
}
sweep amr amr_default 0.2:3.6:18
sweep amr_strip amr_default 0.2:3.6:18 --set film.easy_axis_frame=strip
sweep amr_ignored amr_default 0.2:3.6:18 --set film.ends=ignored
sweep amr_walls amr_default 0.2:3.6:18 --set film.wall_propagation_mT=0.056
sweep tmr tmr_default 0.1:1.8:35
sweep tmr_nowalls tmr_default 0.1:1.8:18 --set film.wall_propagation_mT=0
/usr/bin/python3 "$SRC/tools/plot_distance.py" "$OUT/hme_vs_distance.png" "$SRC/tools/data" \
  "AMR strips, the default (amr_default)=$OUT/amr/sweep.csv" \
  "AMR strips, easy axis along each strip=$OUT/amr_strip/sweep.csv" \
  "AMR strips, ends ignored=$OUT/amr_ignored/sweep.csv" \
  "AMR strips, walls at permalloy's Hc (0.056 mT)=$OUT/amr_walls/sweep.csv" \
  "TMR disc, walls at the 0.5 mT bound (tmr_default)=$OUT/tmr/sweep.csv" \
  "TMR disc without walls=$OUT/tmr_nowalls/sweep.csv"
