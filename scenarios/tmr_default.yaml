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
  # The free layer of the junctions: a disc 10 um across of 5 nm NiFe/CoFeB. An
  # angle sensor's free layer is round, so that it has no shape anisotropy of its own to pull
  # it off the field's direction. Its hysteresis is the rim's: the cells near the edge see a
  # strong local demagnetizing field, easy along the rim's tangent, which turns through every
  # direction (the edge quadrature with rounded ends, docs/film.md); no free hard fraction.
  ensemble: edge_quadrature
  hard_fraction: 0
  ends: rounded
  # A disc has no strip directions: the induced axis in each cell's own frame, 3 strata.
  easy_axis_frame: strip
  axis_nodes: 3
  # 96 distance nodes, 32 tangents of the rim and one H_K stratum. With wall motion the rim's
  # reversals come at the tangents' angles, smoothed by the tangents' stagger from one distance
  # node to the next: doubling the distance nodes or the tangents moves HME by at most 2.6% and
  # 3.8%, doubling the H_K strata by 2.1% from 0.25 mm on (5.5% at 0.2 mm, 0.008 deg), over
  # 0.2-0.725 mm every 0.025 mm (docs/film.md).
  edge_nodes: 96
  end_nodes: 32
  hk_nodes: 1
  length_um: 10
  width_um: 10
  thickness_nm: 5
  # The rim's edge domains reverse by wall motion once the field along their axis, against
  # them, passes the free layer's propagation field (Kondorsky's rule, docs/film.md "Wall
  # motion"). A patent on CoFeB/MgO/CoFeB junctions ("Method and system for providing a
  # magnetoresistive structure") asks of the free layer a coercivity of at most 5 Oe; the
  # scenario takes that bound, 5 Oe = 0.5 mT, as H_p, the hardest layer still called soft. A
  # softer layer has less hysteresis near the working range's end (0.2 mT: about half).
  wall_propagation_mT: 0.5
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
