# TMR encoder with the paper's 1 mm electrical period (two 0.5 mm poles). The free layer is
# coupled to each junction's pinned reference (Neel coupling, 1 mT): the hysteresis width then
# varies over the period (see the suitability spread in report.json), which a Lagging-domain
# model of constant width cannot follow, so the gain is lower than on AMR, as the paper reports.
name: tmr_default
sensor: tmr
scale:
  pole_length_mm: 0.5
  thickness_mm: 0.5
  distance_mm: 0.45
film:
  # The free layer of the junctions (issue 15): 50 um x 10 um, 5 nm of NiFe/CoFeB, not the
  # default element of an AMR strip (its shape anisotropy Ms (Ny - Nx), about 1 mT, is now the
  # free layer's).
  length_um: 50
  width_um: 10
  thickness_nm: 5
  hard_grains: 2048
bridge:
  tmr_ratio: 1.0
  free_layer_coupling_mT: 1.0
electronics:
  gain: 1
motion:
  calibration:
    span_periods: 4
  validation:
    span_periods: 4
    moves: 12
