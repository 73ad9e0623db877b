name: 'amr_default'
seed: 1
sensor: amr
field_source: scale
scale:
  pole_length_mm: 2
  thickness_mm: 1
  remanence_T: 0.25
  soft_iron_backing: false
  transition_width_mm: 0
  model: series
  width_mm: 10
  poles: 201
  pitch_sigma_um: 0
  magnetization_sigma: 0
  distance_mm: 1.3
  lateral_offset_mm: 0
  yaw_deg: 0
  pitch_tilt_deg: 0
  roll_tilt_deg: 0
  runout_amplitude_um: 0
  runout_period_mm: 0
rotating:
  field_mT: 20.106192993919997
  frequency_Hz: 10
linear:
  direction_deg: 0
  amplitude_mT: 5.026548248479999
step:
  field_mT: 10
  direction_deg: 0
  initial_angle_deg: 29.999999999999996
  duration_ns: 49.99999999999999
  samples: 2000
film:
  solver: quasi_static
  model: stoner_wohlfarth
  jiles_atherton:
    ms_kA_per_m: 1600
    a_A_per_m: 1100
    k_A_per_m: 400
    c: 0.2
    alpha: 0.0016
  grains: 16
  hk_median_mT: 0.5
  hk_sigma: 0.3
  hard_fraction: 0.1
  hard_grains: 1024
  hard_hk_median_mT: 20
  hard_hk_sigma: 0.7
  stratified: true
  ensemble: grains
  edge_nodes: 64
  hk_nodes: 3
  axis_nodes: 3
  easy_axis: normal
  easy_axis_mean_deg: 0
  easy_axis_sigma_deg: 5
  ms_kA_per_m: 800
  length_um: 2000.0000000000002
  width_um: 1000.0000000000001
  thickness_nm: 29.999999999999996
  coupling_mT: 0
  damping: 0.02
bridge:
  r0_ohm: 1000
  dr_over_r0: 0.027
  barber_poles: false
  rp_ohm: 10000
  tmr_ratio: 1
  exchange_bias_mT: 0
  free_layer_coupling_mT: 0
electronics:
  supply_V: 5
  gain: 20
  offset_a_mV: 0
  offset_b_mV: 0
  gain_mismatch: 0
  phase_error_deg: 0
  noise_nV_per_sqrtHz: 20
  bandwidth_kHz: 100
  adc_bits: 16
  adc_range_V: 2.5
  sample_rate_kHz: 100
  ellipse_correction: true
  min_amplitude_ratio: 0.5
motion:
  speed_mm_per_s: 10
  calibration:
    span_periods: 6
    step_deg: 2
    turn_deg: 90
  validation:
    span_periods: 6
    step_deg: 2
    moves: 24
    min_move_deg: 200
    profile: random
    cycles: 3
    csv: ''
compensator:
  domains: 4
  length_deg: 0
  input: output
  mode: auto
  method: whole_sweep
  model: plain
  common_mode_periods: 0
  filter: 0
  refine: false
  max_domains: 6

