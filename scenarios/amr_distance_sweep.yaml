# The sensing-distance study: amr_default, swept with
#   xmrsim sweep scenarios/amr_distance_sweep.yaml --set scale.distance_mm=0.2:3.2:31 -j 2 -o DIR
# HME before compensation rises as the scale's field weakens with distance, from the strips'
# own edge domains (docs/film.md), up to the working range's end; every point beyond is flagged
# field_too_weak (ctest Sweep.DistanceStudyRisesToTheFlag).
name: amr_distance_sweep
