# amr_default's scale and bridges with realistic AMR elements (issue 15): permalloy strips
# 20 um wide, 30 nm thick and 100 um long with semicircular ends, whose hysteresis comes from
# the strips' own geometry instead of a free "hard fraction": the cells near an edge see a strong
# local demagnetizing field, easy along the edge's tangent (the edge-domain quadrature,
# docs/film.md). The film's induced axis is the chip's (film.easy_axis_frame: chip): it was set
# by one field across the wafer, so each of the four strip directions meets it at its own angle
# (the second-harmonic error of Guo, Deng and Wang 2017), and the four strips share one set of
# end cells. The position model (order 4) follows the ripple that leaves over the period, kept
# only where it wins on held-out data, as are the near ties of L.
# HME rises monotonically with the distance over the whole working range (0.050 deg at 0.2 mm
# to 3.1 deg at 2.75 mm) and every point beyond is flagged. Not yet the default: a run costs
# 0.6 s (amr_default's budget is 0.5 s), and the gain does not converge between quadratures at
# every distance (docs/film.md).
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
compensator:
  domains: 4
  model: position
  modulation_order: 4
