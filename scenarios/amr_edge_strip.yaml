# amr_default's grounded AMR sensor (the edge-domain strip film, docs/film.md) with the
# position model: the plain model leaves a ripple of the hysteresis width over the period (the
# four strip directions meet the chip's induced axis at their own angles, the second-harmonic
# error of Guo, Deng and Wang 2017); the position model (order 4) follows it, kept only where it
# wins on held-out data, as are the near ties of L.
# The quadrature is amr_default's. Doubling any of its four counts, on a 0.1 mm grid over
# 0.2-2.6 mm, moves HME by 3.1% at most. HME rises monotonically with the distance over the
# whole working range (0.048 deg at 0.2 mm to 3.0 deg at 2.75 mm) and every point beyond is
# flagged.
name: amr_edge_strip
compensator:
  domains: auto  # N chosen by the calibration sweep's fit residual, 1 to 16
  model: position
  modulation_order: 4
