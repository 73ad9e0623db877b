# amr_default's scale and bridges with a vector Jiles-Atherton film instead of the
# Stoner-Wohlfarth ensemble (docs/film.md). The material is the Jiles-Atherton 1986 benchmark
# (Ms 1600 kA/m, a 1100 A/m, k 400 A/m, c 0.2, alpha 0.0016: Hc 407 A/m on its major loop) with
# a uniaxial anisotropy along the strip of Ku 400 J/m^3 (mu0 H_K = 2 Ku / Ms = 0.5 mT, the
# Stoner-Wohlfarth film's median). In the scale's rotating field the film lags by a nearly
# constant angle that flips within a few degrees after each reversal.
name: amr_jiles_atherton
sensor: amr
scale:
  pole_length_mm: 2.0
  thickness_mm: 1.0
  remanence_T: 0.25
  distance_mm: 1.3
film:
  model: jiles_atherton
  # A 1 mm x 2 mm element: the JA loop is the material's, without a strip's shape anisotropy.
  width_um: 1000
  length_um: 2000
  ensemble: grains
  ends: ignored
  easy_axis_frame: strip
  jiles_atherton:
    ms_kA_per_m: 1600
    a_A_per_m: 1100
    k_A_per_m: 400
    c: 0.2
    alpha: 0.0016
    ku_J_per_m3: 400
    easy_axis_deg: 0
compensator:
  domains: auto  # N chosen by the calibration sweep's fit residual, 1 to 16
