# tmr_default with the Ceres refinement: N (1..6) and L are chosen on the first half of the
# validation run, and HME is rated on the second half, for the paper's parameters and the refined
# ones alike (report.json: refinement.paper_gain against gain).
name: tmr_refined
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
compensator:
  refine: true
  max_domains: 6
