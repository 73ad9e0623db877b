# amr_default's scale and bridges with realistic AMR elements: permalloy strips
# 20 um wide, 30 nm thick and 100 um long with semicircular ends, whose hysteresis comes from
# the strips' own geometry instead of a free "hard fraction": the cells near an edge see a strong
# local demagnetizing field, easy along the edge's tangent (the edge-domain quadrature,
# docs/film.md). The film's induced axis is the chip's (film.easy_axis_frame: chip): it was set
# by one field across the wafer, so each of the four strip directions meets it at its own angle
# (the second-harmonic error of Guo, Deng and Wang 2017), and the four strips share one set of
# end cells. The position model (order 4) follows the ripple that leaves over the period, kept
# only where it wins on held-out data, as are the near ties of L.
# The quadrature: 96 edge nodes x (2 H_K x 2 axis strata) on the sides, 96 x 16 tangents on
# the shared ends. Doubling any of the four counts, on a 0.1 mm grid over 0.2-2.6 mm, moves HME
# by 3.1% at most and the gain by up to 6.3 points (the held-out choice among near-equal models).
# HME rises monotonically with the distance over the whole working range (0.048 deg at 0.2 mm
# to 3.0 deg at 2.75 mm) and every point beyond is flagged. Not yet the default (docs/film.md).
name: amr_edge_strip
sensor: amr
scale:
  pole_length_mm: 2.0
  thickness_mm: 1.0
  remanence_T: 0.25
  distance_mm: 1.3
film:
  ensemble: edge_quadrature
  hard_fraction: 0
  ends: rounded
  width_um: 20
  thickness_nm: 30
  length_um: 100
  easy_axis_frame: chip
  edge_nodes: 96
  hk_nodes: 2
  axis_nodes: 2
compensator:
  domains: auto  # N chosen by the calibration sweep's fit residual, 1 to 16
  model: position
  modulation_order: 4
