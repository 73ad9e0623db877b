# Distance-scheduled compensation (docs/compensator.md, "Scheduled models"): the sensing-distance
# study's sensor (amr_distance_sweep) with type calibrations at 1.2, 1.5, 1.8, 2.1 and 2.4 mm
# (HME about 0.09 to 1.0 deg), scheduled per sample on the read head's field-magnitude channel.
# Swept over distance,
#   xmrsim sweep scenarios/amr_schedule.yaml --set scale.distance_mm=1.2:2.4:13 -j 2 -o DIR
# sweep.csv holds three gains per distance: `gain` (calibrated at that distance, in situ),
# `gain_nominal` (the model calibrated at 1.8 mm, as a fixed install would use it) and
# `gain_scheduled`; tools/plot_schedule.py draws them (docs/figures/schedule_gain.png).
name: amr_schedule
scale:
  distance_mm: 2.1
electronics:
  field_channel_noise_mT: 0.05
compensator:
  schedule:
    sets: 5
    from_mm: 1.2
    to_mm: 2.4
    nominal_mm: 1.8
    variable: field_channel
    interpolation: geometric
