# The sensing-distance study: amr_default, swept with
#   xmrsim sweep scenarios/amr_distance_sweep.yaml --set scale.distance_mm=0.2:1.5:14 -j 2 -o DIR
# HME before compensation rises as the scale's field weakens with distance.
name: amr_distance_sweep
film:
  hard_grains: 4096
