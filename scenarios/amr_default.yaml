# AMR encoder over a 2 mm pole scale at a sensing distance of 1.3 mm: the built-in default
# (`xmrsim run` without a scenario runs exactly this). Keys not given take the defaults listed
# in scenarios/README.md; the main ones are spelled out here.
name: amr_default
sensor: amr
scale:
  pole_length_mm: 2.0
  thickness_mm: 1.0
  remanence_T: 0.25
  distance_mm: 1.3
film:
  grains: 16
  hk_median_mT: 0.5
  hard_fraction: 0.1
  hard_grains: 1024
  # Spent on the hysteretic window of the fields met at the distance (film.hard_window).
  hard_window: true
  hard_hk_median_mT: 20
  hard_hk_sigma: 0.7
compensator:
  domains: auto  # N chosen by the calibration sweep's fit residual, 1 to 16
