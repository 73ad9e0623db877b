# AMR encoder over a 2 mm pole scale at a sensing distance of 1.3 mm: the built-in default
# (`xmrsim run` without a scenario runs exactly this). Keys not given take the defaults listed
# in docs/reference/scenario_keys.md; the main ones are spelled out here.
#
# The elements are permalloy strips 20 um wide, 30 nm thick and 100 um long with semicircular
# ends. Their hysteresis comes from their own geometry, not from a free "hard fraction": the
# cells near an edge see a strong local demagnetizing field, easy along the edge's tangent (the
# edge-domain quadrature, docs/film.md). The film's induced axis is the chip's
# (film.easy_axis_frame: chip): set by one field across the wafer, each of the four strip
# directions meets it at its own angle. HME rises monotonically with the distance over the whole
# working range and every point beyond is flagged (ctest Sweep.DistanceStudyRisesToTheFlag).
name: amr_default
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
  # The quadrature: 96 edge nodes x (2 H_K x 2 axis strata) on the sides, 96 x 16 tangents on
  # the shared ends.
  edge_nodes: 96
  hk_nodes: 2
  axis_nodes: 2
  end_nodes: 16
compensator:
  domains: auto  # N chosen by the calibration sweep's fit residual, 1 to 16
